//! The named golden-trajectory scenarios: how each is generated and how a stored one is
//! checked.
//!
//! A scenario fixes an environment configuration, a seed and the agents that choose the
//! actions. Generation plays it and emits [`StepRecord`]s; checking plays it again and
//! compares every record (actions, reward bits, status, state digest) with the stored file,
//! so a replay checks the rules, the agents and the RNG at once. `soccerlab fixtures bless`
//! writes the files; `soccerlab fixtures check` and the conformance crate (`tests/`) compare
//! them on every CI target.
//!
//! Training scenarios (`*-train-*`) store one record per game instead of per step:
//! `actions = [result (0 win, 1 loss, 2 draw), steps]`, `rewards = [epsilon bits, summed
//! reward bits]`, `digest` = FNV-1a of the Q-table after the game. The Pen Football PPO
//! scenario stores one record per update (its fields are documented at
//! `Scenario::train_pen_ppo`).

use crate::env::{Env, MAX_AGENTS};
use crate::grid::{self, Config, Homes, Ownership, Preset};
use crate::learn::par::{Runner, Sequential};
use crate::pen::{self, drill::Drill};
use crate::pitch;
use crate::policy::{Seats, Versus, grid::HandCoded, pen::Bot};
use crate::rng::{Purpose, Rng};
use crate::systems::{AnyEnv, PenVersus};
use crate::trace::{self, DecodeError, FIXTURE_MAGIC, FIXTURE_VERSION, Header, StepRecord};

/// A golden scenario.
#[derive(Clone, Copy, Debug)]
pub struct Scenario {
    /// File stem under `fixtures/<env>/`.
    pub name: &'static str,
    /// The environment family (`grid`).
    pub env: &'static str,
    /// What it covers.
    pub about: &'static str,
    /// Seed.
    pub seed: u64,
    /// Steps (or games, for training scenarios).
    pub length: u32,
    kind: Kind,
}

// The pitch variant carries a whole start frame and reward grid; the table is const data
// (no allocation to box it into), so the size difference is accepted.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug)]
enum Kind {
    /// Step a game with two kinds of agent (left team, right team).
    Play {
        cfg: Config,
        left: Actor,
        right: Actor,
        every: u32,
    },
    /// Train a Q-learner against the hand-coded agent.
    TrainVsHandCoded { cfg: Config },
    /// Train a small Pen Football PPO agent against `atul` on both sides
    /// ([`crate::train::pen::update`]): one record per update.
    TrainPenPpo,
    /// Train a small feudal manager/worker policy against `atul` on both sides
    /// ([`crate::train::pen::feudal::update`]): one record per update.
    TrainPenFeudal,
    /// A short pitch DDQN run on the first projection-IRL weights (unit norm), then one IRL step
    /// ([`crate::train::pitch`]): one record per episode and one for the projection.
    TrainPitchDdqnIrl,
    /// Step a Pen Football environment whose blue is a built-in bot (the versus wrapper);
    /// red chooses from the script.
    PenVersus {
        cfg: pen::env::Config,
        bot: &'static str,
        red: PenActor,
        every: u32,
    },
    /// Step a Pen Football environment; `blue` is used only in two-player mode.
    PenPlay {
        cfg: pen::env::Config,
        red: PenActor,
        blue: PenActor,
        every: u32,
    },
    /// Step the pitch environment (four attackers) against the rule-based defence.
    PitchPlay {
        cfg: pitch::env::Config,
        actor: PitchActor,
        every: u32,
    },
}

/// Who chooses the pitch attackers' actions.
#[derive(Clone, Copy, Debug)]
enum PitchActor {
    /// Uniform over the 12 actions, from the scenario's script stream.
    Random,
    /// A forward-leaning script from the script stream: per attacker and step, 30 % right,
    /// 15 % top-right, 15 % bottom-right, 5 % each short pass, high pass and shot, the
    /// remaining 25 % uniform over the 12 actions.
    Forward,
}

/// The pitch script's action for one attacker.
fn pitch_action(actor: PitchActor, rng: &mut Rng) -> u32 {
    match actor {
        PitchActor::Random => rng.below(12),
        PitchActor::Forward => match rng.below(20) {
            0..=5 => pitch::Action::Right.index(),
            6..=8 => pitch::Action::TopRight.index(),
            9..=11 => pitch::Action::BottomRight.index(),
            12 => pitch::Action::ShortPass.index(),
            13 => pitch::Action::HighPass.index(),
            14 => pitch::Action::Shot.index(),
            _ => rng.below(12),
        },
    }
}

/// Who chooses a Pen Football agent's action (in its own frame).
#[derive(Clone, Copy, Debug)]
enum PenActor {
    /// Uniform 3 bits from the scenario's script stream.
    Random,
    /// `atulPolicy` on the agent's own observation.
    Atul,
    /// Scripted schedule A of `reference/pen-football.md` §17 (formulas in game key space,
    /// turned into the agent's own frame: blue's left/right swapped).
    ScheduleA,
}

const fn pen_drill(drill: Drill, par: f32) -> Kind {
    Kind::PenPlay {
        cfg: pen::env::Config::drill(pen::Preset::Default, drill, par),
        red: PenActor::Random,
        blue: PenActor::Random,
        every: 30,
    }
}

#[derive(Clone, Copy, Debug)]
enum Actor {
    Random,
    HandCoded,
    /// The hand-coded agent with one action in five replaced by a random one, so that
    /// deterministic match-ups do not repeat the same game.
    NoisyHandCoded,
}

// The gss scenarios were written when every game used the hand-coded client's homes; they
// keep that set-up (it is still one of GSS's), and `grid-gss-3v3-default-homes-random`
// pins GSS's own defaults.
const fn gss_teams(n: u8) -> Config {
    let mut c = Config::preset(Preset::Gss);
    c.team_size = n;
    c.rows = 10;
    c.cols = 18;
    c.moves = grid::MoveSet::Kings;
    c.homes = [Homes::HandCoded; 2];
    c
}

const fn gss_1v1() -> Config {
    let mut c = Config::preset(Preset::Gss);
    c.homes = [Homes::HandCoded; 2];
    c
}

const fn gss_3v3_homes() -> Config {
    let mut c = Config::preset(Preset::Gss);
    c.team_size = 3;
    c.homes = [Homes::Gss, Homes::RandomClient];
    c.kickoff = grid::Kickoff::Conceding;
    c
}

const fn gss_2v2() -> Config {
    let mut c = Config::preset(Preset::Gss);
    c.team_size = 2;
    c.homes = [Homes::HandCoded; 2];
    c
}

const fn paper(p: f32) -> Config {
    let mut c = Config::preset(Preset::Paper);
    c.ownership = Ownership::Tackle { p_steal: p };
    c
}

/// Every scenario, in a fixed order.
pub const SCENARIOS: &[Scenario] = &[
    Scenario {
        name: "grid-gss-1v1-random",
        env: "grid",
        about: "gss rules, 1 v 1, both players uniformly random (lotteries, bumps, wall pushes)",
        seed: 1,
        length: 600,
        kind: Kind::Play {
            cfg: gss_1v1(),
            left: Actor::Random,
            right: Actor::Random,
            every: 25,
        },
    },
    Scenario {
        name: "grid-gss-1v1-hc-vs-random",
        env: "grid",
        about: "gss rules, 1 v 1, hand-coded left against random right",
        seed: 2,
        length: 400,
        kind: Kind::Play {
            cfg: gss_1v1(),
            left: Actor::HandCoded,
            right: Actor::Random,
            every: 25,
        },
    },
    Scenario {
        name: "grid-gss-3v3-homes-kickoff-random",
        env: "grid",
        about: "gss rules, 3 v 3 on 6 x 8, GSS's default homes (left) against the random client's (right), the conceding team kicks off each episode, random play",
        seed: 8,
        length: 600,
        kind: Kind::Play {
            cfg: gss_3v3_homes(),
            left: Actor::Random,
            right: Actor::Random,
            every: 25,
        },
    },
    Scenario {
        name: "grid-gss-3v3-kings-hc-vs-random",
        env: "grid",
        about: "gss rules, 3 v 3 on 10 x 18 with diagonals and passes, noisy hand-coded against random",
        seed: 3,
        length: 600,
        kind: Kind::Play {
            cfg: gss_teams(3),
            left: Actor::NoisyHandCoded,
            right: Actor::Random,
            every: 25,
        },
    },
    Scenario {
        name: "grid-gss-2v2-hc-vs-hc",
        env: "grid",
        about: "gss rules, 2 v 2 on 6 x 8, noisy hand-coded on both sides (passes, interceptions)",
        seed: 4,
        length: 600,
        kind: Kind::Play {
            cfg: gss_2v2(),
            left: Actor::NoisyHandCoded,
            right: Actor::NoisyHandCoded,
            every: 25,
        },
    },
    Scenario {
        name: "grid-paper-p05-random-vs-hc",
        env: "grid",
        about: "paper rules, tackle_p 0.5, random against hand-coded, reward strategy 3",
        seed: 5,
        length: 500,
        kind: Kind::Play {
            cfg: paper(0.5),
            left: Actor::Random,
            right: Actor::HandCoded,
            every: 25,
        },
    },
    Scenario {
        name: "grid-paper-p08-hc-vs-hc",
        env: "grid",
        about: "paper rules, tackle_p 0.8, noisy hand-coded on both sides",
        seed: 6,
        length: 500,
        kind: Kind::Play {
            cfg: paper(0.8),
            left: Actor::NoisyHandCoded,
            right: Actor::NoisyHandCoded,
            every: 25,
        },
    },
    Scenario {
        name: "grid-paper-train-vs-hc",
        env: "grid",
        about: "paper rules, Q-learning (relative states, strategy 3) against hand-coded, 300 games",
        seed: 7,
        length: 300,
        kind: Kind::TrainVsHandCoded { cfg: paper(0.5) },
    },
    Scenario {
        name: "pen-default-train-ppo-vs-atul",
        env: "pen",
        about: "default preset, PPO (12-16-16-7, 2 workers x 2 copies x 16 steps, minibatch 32 in 2 chunks, 2 epochs, every option on) against atul on both sides, 6 updates",
        seed: 15,
        length: 6,
        kind: Kind::TrainPenPpo,
    },
    Scenario {
        name: "pen-default-train-feudal-vs-atul",
        env: "pen",
        about: "default preset, feudal PPO (12 obs, goals of 4, hidden 16, window 10; 2 workers x 2 copies x 16 steps, minibatch 32, 2 epochs, advantage normalisation, value and gradient clipping, lr to 0) against atul on both sides, 6 updates",
        seed: 16,
        length: 6,
        kind: Kind::TrainPenFeudal,
    },
    Scenario {
        name: "pitch-default-train-ddqn-irl",
        env: "pitch",
        about: "pitch 4 v 8 default start: mu_E of the scripted attack, mu(0) of random play, w(1) = mu_E - mu(0); DDQN (61-8-12, batch 8, 4-step returns, prioritized replay of 128) on R_basic + w(1).phi / |w(1)| for 10 episodes; mu(1) of its greedy play and one projection step per attacker",
        seed: 41,
        length: 10,
        kind: Kind::TrainPitchDdqnIrl,
    },
    Scenario {
        name: "pen-classic-2p-schedule-a",
        env: "pen",
        about: "classic preset, two players, scripted schedule A of the reference (section 17): no kicks, no goals",
        seed: 11,
        length: 300,
        kind: Kind::PenPlay {
            cfg: pen::env::Config::two_player(pen::Preset::Classic),
            red: PenActor::ScheduleA,
            blue: PenActor::ScheduleA,
            every: 50,
        },
    },
    Scenario {
        name: "pen-default-2p-random",
        env: "pen",
        about: "default preset, two players, uniformly random bits, score reward, first goal ends",
        seed: 12,
        length: 1200,
        kind: Kind::PenPlay {
            cfg: pen::env::Config::two_player(pen::Preset::Default),
            red: PenActor::Random,
            blue: PenActor::Random,
            every: 100,
        },
    },
    Scenario {
        name: "pen-classic-atul-vs-atul",
        env: "pen",
        about: "classic preset, atul against atul: blue scores at tick 76 every episode (tie-break bias)",
        seed: 13,
        length: 160,
        kind: Kind::PenPlay {
            cfg: pen::env::Config::two_player(pen::Preset::Classic),
            red: PenActor::Atul,
            blue: PenActor::Atul,
            every: 20,
        },
    },
    Scenario {
        name: "pen-default-versus-atul-random",
        env: "pen",
        about: "default preset, random red against the built-in atul bot, paper shaped reward",
        seed: 14,
        length: 600,
        kind: Kind::PenVersus {
            cfg: {
                let mut c = pen::env::Config::two_player(pen::Preset::Default);
                c.reward = pen::reward::Reward::PAPER;
                c
            },
            bot: "atul",
            red: PenActor::Random,
            every: 50,
        },
    },
    Scenario {
        name: "pen-default-drill-block-random",
        env: "pen",
        about: "default preset, drill block (generated shots), random red",
        seed: 21,
        length: 300,
        kind: pen_drill(Drill::Block, 0.0),
    },
    Scenario {
        name: "pen-default-drill-block_nobounce-random",
        env: "pen",
        about: "default preset, drill block_nobounce (generated shots), random red",
        seed: 22,
        length: 300,
        kind: pen_drill(Drill::BlockNoBounce, 0.0),
    },
    Scenario {
        name: "pen-default-drill-shoot_left-random",
        env: "pen",
        about: "default preset, drill shoot_left, par -0.6, random red",
        seed: 23,
        length: 300,
        kind: pen_drill(Drill::ShootLeft, -0.6),
    },
    Scenario {
        name: "pen-default-drill-shoot_right-random",
        env: "pen",
        about: "default preset, drill shoot_right, par -0.5, random red",
        seed: 24,
        length: 300,
        kind: pen_drill(Drill::ShootRight, -0.5),
    },
    Scenario {
        name: "pen-default-drill-hit_left_wall-random",
        env: "pen",
        about: "default preset, drill hit_left_wall, par 0.3, random red",
        seed: 25,
        length: 300,
        kind: pen_drill(Drill::HitLeftWall, 0.3),
    },
    Scenario {
        name: "pen-default-drill-hit_right_wall-random",
        env: "pen",
        about: "default preset, drill hit_right_wall, par 0.3, random red",
        seed: 26,
        length: 300,
        kind: pen_drill(Drill::HitRightWall, 0.3),
    },
    Scenario {
        name: "pen-default-drill-volley-random",
        env: "pen",
        about: "default preset, drill volley, par -0.3, random red",
        seed: 27,
        length: 300,
        kind: pen_drill(Drill::Volley, -0.3),
    },
    Scenario {
        name: "pen-default-drill-prepare-random",
        env: "pen",
        about: "default preset, drill prepare, par 0.5, random red",
        seed: 28,
        length: 300,
        kind: pen_drill(Drill::Prepare, 0.5),
    },
    Scenario {
        name: "pen-default-curriculum-random",
        env: "pen",
        about: "default preset, curriculum mix (drill and par drawn per episode), random red",
        seed: 29,
        length: 600,
        kind: Kind::PenPlay {
            cfg: pen::env::Config::curriculum(pen::Preset::Default),
            red: PenActor::Random,
            blue: PenActor::Random,
            every: 50,
        },
    },
    Scenario {
        name: "pitch-default-random",
        env: "pitch",
        about: "pitch 4 v 8, default cut-back start, rule-based defence, uniformly random attackers",
        seed: 31,
        length: 400,
        kind: Kind::PitchPlay {
            cfg: pitch::env::Config::DEFAULT,
            actor: PitchActor::Random,
            every: 25,
        },
    },
    Scenario {
        name: "pitch-default-forward",
        env: "pitch",
        about: "pitch 4 v 8, default start, forward-leaning scripted attackers (runs, passes, shots)",
        seed: 32,
        length: 400,
        kind: Kind::PitchPlay {
            cfg: pitch::env::Config::DEFAULT,
            actor: PitchActor::Forward,
            every: 25,
        },
    },
    Scenario {
        name: "pitch-sprint-nooffside-actor-forward",
        env: "pitch",
        about: "pitch 4 v 8, attackers at 8 m/s, offside off, hard defence (difficulty 1), actor credit, forward script",
        seed: 33,
        length: 300,
        kind: Kind::PitchPlay {
            cfg: {
                let mut c = pitch::env::Config::DEFAULT;
                c.attacker_speed = 8.0;
                c.offside = false;
                c.difficulty = 1.0;
                c.reward.credit = pitch::reward::Credit::Actor;
                c
            },
            actor: PitchActor::Forward,
            every: 25,
        },
    },
];

/// Looks a scenario up by name.
pub fn find(name: &str) -> Option<&'static Scenario> {
    SCENARIOS.iter().find(|s| s.name == name)
}

/// Largest Q-table a scenario needs, in values.
pub const MAX_TABLE: usize = 4_608 * 4;

impl Scenario {
    /// A fresh environment of the scenario (not yet reset), for replaying its recorded
    /// actions from outside (the Python host's conformance test); `None` for training
    /// scenarios, whose records are games, not steps.
    pub fn env(&self) -> Option<AnyEnv> {
        match self.kind {
            Kind::Play { cfg, .. } => grid::Env::new(cfg).ok().map(Into::into),
            Kind::TrainVsHandCoded { .. }
            | Kind::TrainPenPpo
            | Kind::TrainPenFeudal
            | Kind::TrainPitchDdqnIrl => None,
            Kind::PenVersus { cfg, bot, .. } => pen_versus(cfg, bot).map(Into::into),
            Kind::PenPlay { cfg, .. } => pen::Env::new(cfg).ok().map(Into::into),
            Kind::PitchPlay { cfg, .. } => pitch::Env::new(cfg).ok().map(Into::into),
        }
    }

    /// How often (in steps) the text form shows a render; 0 for never.
    pub fn render_every(&self) -> u32 {
        match self.kind {
            Kind::Play { every, .. } => every,
            Kind::TrainVsHandCoded { .. }
            | Kind::TrainPenPpo
            | Kind::TrainPenFeudal
            | Kind::TrainPitchDdqnIrl => 0,
            Kind::PenVersus { every, .. } => every,
            Kind::PenPlay { every, .. } => every,
            Kind::PitchPlay { every, .. } => every,
        }
    }

    /// Plays the scenario, handing the header and then every record to `sink`, and every
    /// `render_every` steps the game to `on_render` (before the step's record). `table` is
    /// scratch storage for training scenarios (at least [`MAX_TABLE`] values).
    pub fn generate(
        &self,
        table: &mut [f32],
        sink: impl FnMut(Record<'_>),
        on_render: impl FnMut(u32, &dyn Env),
    ) {
        self.generate_with(table, sink, on_render, &mut Sequential)
    }

    /// [`Scenario::generate`] with the training scenarios' data-parallel jobs on `runner`
    /// (the records are the same for any runner: the conformance crate checks it with
    /// threads).
    pub fn generate_with<R: Runner>(
        &self,
        table: &mut [f32],
        mut sink: impl FnMut(Record<'_>),
        mut on_render: impl FnMut(u32, &dyn Env),
        runner: &mut R,
    ) {
        match self.kind {
            Kind::TrainPenPpo => self.train_pen_ppo(&mut sink, runner),
            Kind::TrainPenFeudal => self.train_pen_feudal(&mut sink, runner),
            Kind::TrainPitchDdqnIrl => self.train_pitch_ddqn_irl(&mut sink),
            Kind::Play {
                cfg,
                left,
                right,
                every,
            } => {
                let Ok(mut game) = grid::Env::new(cfg) else {
                    return;
                };
                let half = game.agents() / 2;
                self.play(
                    &mut game,
                    every,
                    &mut sink,
                    &mut on_render,
                    |game, i, rng| {
                        let actor = if i < half { left } else { right };
                        let random = |rng: &mut Rng| rng.below(game.action_count(i));
                        let hand_coded = || grid::agents::hand_coded(game, i).index(game.config());
                        match actor {
                            Actor::Random => random(rng),
                            Actor::HandCoded => hand_coded(),
                            Actor::NoisyHandCoded => {
                                if rng.below(5) == 0 {
                                    random(rng)
                                } else {
                                    hand_coded()
                                }
                            }
                        }
                    },
                );
            }
            Kind::TrainVsHandCoded { cfg } => {
                use crate::train::grid_q::{GameResult, Learner, Opponent, Trainer};
                let learner = Learner::PAPER;
                let (s, a) = learner.table_shape(&cfg);
                let Some(values) = table.get_mut(..(s * a) as usize) else {
                    return;
                };
                values.fill(0.0);
                let Ok(mut trainer) =
                    Trainer::new(cfg, learner, Opponent::Fixed(HandCoded), values, self.seed)
                else {
                    return;
                };
                sink(Record::Header(
                    self.header(trace::digest_f32s(trainer.table().values())),
                ));
                for t in 0..self.length {
                    let g = trainer.play_game();
                    let code = match g.result {
                        GameResult::Win => 0,
                        GameResult::Loss => 1,
                        GameResult::Draw => 2,
                    };
                    let rec = StepRecord {
                        t,
                        actions: [code, g.steps.min(u16::MAX as u32) as u16]
                            .into_iter()
                            .collect(),
                        rewards: [g.epsilon.to_bits(), g.reward.to_bits()]
                            .into_iter()
                            .collect(),
                        status: 0,
                        digest: trace::digest_f32s(trainer.table().values()),
                        reset_seed: 0,
                    };
                    sink(Record::Step(&rec));
                }
            }
            Kind::PenVersus {
                cfg,
                bot,
                red,
                every,
            } => {
                let Some(mut env) = pen_versus(cfg, bot) else {
                    return;
                };
                self.play(&mut env, every, &mut sink, &mut on_render, |env, i, rng| {
                    pen_action(red, env.inner(), i, rng)
                });
            }
            Kind::PenPlay {
                cfg,
                red,
                blue,
                every,
            } => {
                let Ok(mut env) = pen::Env::new(cfg) else {
                    return;
                };
                self.play(&mut env, every, &mut sink, &mut on_render, |env, i, rng| {
                    pen_action(if i == 0 { red } else { blue }, env, i, rng)
                });
            }
            Kind::PitchPlay { cfg, actor, every } => {
                let Ok(mut env) = pitch::Env::new(cfg) else {
                    return;
                };
                self.play(&mut env, every, &mut sink, &mut on_render, |_, _, rng| {
                    pitch_action(actor, rng)
                });
            }
        }
    }

    /// Resets `env` with the scenario's seed, emits the header, then plays `length` steps:
    /// every agent's action from `choose` (in agent order, one shared script RNG), one record
    /// per step, a reset with a derived seed after every episode, a render every `every` steps.
    fn play<E: Env>(
        &self,
        env: &mut E,
        every: u32,
        sink: &mut impl FnMut(Record<'_>),
        on_render: &mut impl FnMut(u32, &dyn Env),
        mut choose: impl FnMut(&E, usize, &mut Rng) -> u32,
    ) {
        env.reset(self.seed);
        sink(Record::Header(self.header(env.digest())));
        let mut rng = Rng::stream(self.seed, 0, Purpose::SCRIPT);
        let n = env.agents().min(MAX_AGENTS);
        let mut actions = [0u32; MAX_AGENTS];
        let mut rewards = [0.0f32; MAX_AGENTS];
        let mut episode = 0u64;
        for t in 0..self.length {
            if every > 0 && t % every == 0 {
                on_render(t, env);
            }
            for (i, a) in actions[..n].iter_mut().enumerate() {
                *a = choose(env, i, &mut rng);
            }
            let status = env
                .step(&actions[..n], &mut rewards[..n])
                .unwrap_or_default();
            let mut rec = StepRecord {
                t,
                actions: actions[..n].iter().map(|&a| a as u16).collect(),
                rewards: rewards[..n].iter().map(|r| r.to_bits()).collect(),
                status: status.terminated as u8 | (status.truncated as u8) << 1,
                digest: env.digest(),
                reset_seed: 0,
            };
            if status.done() {
                episode += 1;
                rec.reset_seed = crate::rng::episode_seed(self.seed, episode);
                env.reset(rec.reset_seed);
            }
            sink(Record::Step(&rec));
        }
    }

    fn header(&self, initial_digest: u64) -> Header {
        let mut name = heapless::String::new();
        let _ = name.push_str(self.name);
        Header {
            magic: FIXTURE_MAGIC,
            version: FIXTURE_VERSION,
            scenario: name,
            seed: self.seed,
            steps: self.length,
            initial_digest,
        }
    }

    /// Plays the scenario again and compares it with a stored fixture file.
    pub fn check(&self, bytes: &[u8], table: &mut [f32]) -> Result<(), Mismatch> {
        self.check_with(bytes, table, &mut Sequential)
    }

    /// [`Scenario::check`] with the training scenarios' jobs on `runner`.
    pub fn check_with<R: Runner>(
        &self,
        bytes: &[u8],
        table: &mut [f32],
        runner: &mut R,
    ) -> Result<(), Mismatch> {
        let (header, mut rest) = trace::read_header(bytes).map_err(Mismatch::Decode)?;
        let mut result = Ok(());
        let mut index = 0u32;
        let mut expected_header: Option<Header> = None;
        self.generate_with(
            table,
            |rec| {
                if result.is_err() {
                    return;
                }
                match rec {
                    Record::Header(h) => expected_header = Some(h),
                    Record::Step(want) => match trace::read_step(rest, index) {
                        Err(e) => result = Err(Mismatch::Decode(e)),
                        Ok((got, tail)) => {
                            rest = tail;
                            if let Some(field) = first_difference(&got, want) {
                                result = Err(Mismatch::Step { t: want.t, field });
                            }
                            index += 1;
                        }
                    },
                }
            },
            |_, _| {},
            runner,
        );
        result?;
        match expected_header {
            Some(h) if h == header => {}
            Some(h)
                if h.scenario != header.scenario
                    || h.seed != header.seed
                    || h.steps != header.steps =>
            {
                return Err(Mismatch::Header);
            }
            Some(_) => return Err(Mismatch::InitialDigest),
            None => return Err(Mismatch::Header),
        }
        if !rest.is_empty() {
            return Err(Mismatch::Decode(DecodeError::TrailingBytes));
        }
        Ok(())
    }
}

impl Scenario {
    /// The Pen Football PPO training scenario: one record per update with
    /// `actions = [games, wins as red, wins as blue, draws, losses]`, `rewards` = the bits of
    /// the update's policy loss, value loss, entropy, approximate KL, clip fraction and
    /// gradient norm, `digest` = FNV-1a of the parameters after the update (the header's
    /// initial digest: after initialisation).
    fn train_pen_ppo<R: Runner>(&self, sink: &mut impl FnMut(Record<'_>), runner: &mut R) {
        use crate::learn::{adam, gae, ppo};
        use crate::policy::{dist::Heads, mlp};
        use crate::train::pen::{self as tp, Arena, Opponent, Sides, Tally};
        const WORKERS: usize = 2;
        const COPIES: usize = 2;
        const HORIZON: usize = 16;
        const N: usize = WORKERS * COPIES * HORIZON;
        const PARAMS: usize = (12 + 1) * 16 + (16 + 1) * 16 + (16 + 1) * 7;
        const WORK: usize = 6144;
        const SCRATCH: usize = 512;
        let Ok(shape) = mlp::Shape::new(12, &[16, 16], 7) else {
            return;
        };
        let cfg = ppo::Config {
            epochs: 2,
            minibatch: 32,
            chunks: 2,
            normalize_advantages: true,
            max_grad_norm: Some(0.5),
            lr_end: Some(0.0),
            clip_value: Some(0.2),
            ..ppo::Config::PEN
        };
        if shape.param_count() != PARAMS
            || ppo::workspace_len(&shape, 32, 2) > WORK
            || WORKERS * tp::scratch_len(&shape, COPIES) > SCRATCH
        {
            return;
        }
        let mut params = [0.0f32; PARAMS];
        if mlp::init(
            &shape,
            &mut params,
            &mut Rng::stream(self.seed, 0, Purpose::INIT),
        )
        .is_err()
        {
            return;
        }
        let mut env_cfg = pen::env::Config::two_player(pen::Preset::Default);
        env_cfg.start_jitter = 1.0;
        let Ok(env) = pen::Env::new(env_cfg) else {
            return;
        };
        let mut arenas: [Arena; WORKERS * COPIES] = core::array::from_fn(|k| {
            Arena::new(
                env.clone(),
                crate::rng::copy_root(self.seed, k as u64),
                Sides::Both.learner(k % COPIES),
                Bot::Atul,
            )
        });
        let (mut m, mut v) = ([0.0f32; PARAMS], [0.0f32; PARAMS]);
        let mut work = [0.0f32; WORK];
        let Ok(adam) = adam::Adam::new(adam::Config::TORCH, &mut m, &mut v) else {
            return;
        };
        let Ok(mut learner) = ppo::Learner::new(cfg, shape, Heads::PEN, adam, &mut work) else {
            return;
        };
        let settings = tp::Settings {
            shape,
            ppo: cfg,
            gae: gae::Config {
                truncation: gae::Truncation::Bootstrap,
                ..gae::Config::PEN
            },
            reward_scale: 0.01,
            copies: COPIES,
        };
        let mut shuffle = Rng::stream(self.seed, 0, Purpose::EXPLORE);
        let (mut obs, mut actions) = ([0.0f32; N * 12], [0u32; N * 3]);
        let (mut logp, mut values, mut rewards) = ([0.0f32; N], [0.0f32; N], [0.0f32; N]);
        let (mut terminated, mut truncated) = ([0u8; N], [0u8; N]);
        let (mut final_values, mut last_values) = ([0.0f32; N], [0.0f32; WORKERS * COPIES]);
        let (mut adv, mut ret) = ([0.0f32; N], [0.0f32; N]);
        let (mut scratch, mut indices) = ([0.0f32; SCRATCH], [0u32; N]);
        sink(Record::Header(self.header(trace::digest_f32s(&params))));
        for t in 0..self.length {
            let mut storage = tp::Storage {
                obs: &mut obs,
                actions: &mut actions,
                logp: &mut logp,
                values: &mut values,
                rewards: &mut rewards,
                terminated: &mut terminated,
                truncated: &mut truncated,
                final_values: &mut final_values,
                last_values: &mut last_values,
                advantages: &mut adv,
                returns: &mut ret,
                scratch: &mut scratch,
                indices: &mut indices,
            };
            let mut tallies = [Tally::default(); WORKERS];
            let opponents = [Opponent::Bot; WORKERS];
            let progress = t as f32 / self.length as f32;
            let Ok(s) = tp::update(
                &settings,
                &mut learner,
                &mut params,
                &mut shuffle,
                &mut arenas,
                &opponents,
                &mut storage,
                &mut tallies,
                progress,
                runner,
            ) else {
                return;
            };
            let mut all = Tally::default();
            for x in &tallies {
                all.add(x);
            }
            let n16 = |x: u32| x.min(u16::MAX as u32) as u16;
            let rec = StepRecord {
                t,
                actions: [
                    n16(all.games()),
                    n16(all.wins[0]),
                    n16(all.wins[1]),
                    n16(all.draws[0] + all.draws[1]),
                    n16(all.losses[0] + all.losses[1]),
                ]
                .into_iter()
                .collect(),
                rewards: [
                    s.policy_loss,
                    s.value_loss,
                    s.entropy,
                    s.approx_kl,
                    s.clip_fraction,
                    s.grad_norm,
                ]
                .iter()
                .map(|x| x.to_bits())
                .collect(),
                status: 0,
                digest: trace::digest_f32s(&params),
                reset_seed: 0,
            };
            sink(Record::Step(&rec));
        }
    }
}

impl Scenario {
    /// The feudal training scenario: one record per update with `actions` as in
    /// `train_pen_ppo`, `rewards` = the bits of the worker's policy loss, value loss and
    /// entropy, the manager's policy loss, value loss and entropy, the summed approximate
    /// KL, the gradient norm and the mean intrinsic reward, `digest` = FNV-1a of the
    /// parameters after the update.
    fn train_pen_feudal<R: Runner>(&self, sink: &mut impl FnMut(Record<'_>), runner: &mut R) {
        use crate::learn::{adam, feudal as lf, gae, ppo};
        use crate::policy::feudal;
        use crate::train::pen::feudal::{self as tf, Memory};
        use crate::train::pen::{self as tp, Arena, Opponent, Sides, Tally};
        const WORKERS: usize = 2;
        const COPIES: usize = 2;
        const HORIZON: usize = 16;
        const G: usize = 4;
        const N: usize = WORKERS * COPIES * HORIZON;
        const PARAMS: usize = 1_460;
        const WORK: usize = 16_384;
        const SCRATCH: usize = 1_024;
        let Ok(shape) = feudal::Shape::new(12, G as u16, 16, 10) else {
            return;
        };
        let cfg = lf::Config {
            ppo: ppo::Config {
                epochs: 2,
                minibatch: 32,
                normalize_advantages: true,
                max_grad_norm: Some(0.5),
                lr_end: Some(0.0),
                clip_value: Some(0.2),
                ..ppo::Config::PEN
            },
            ..lf::Config::PEN
        };
        if shape.param_count() != PARAMS
            || lf::workspace_len(&shape, 32) > WORK
            || WORKERS * tf::scratch_len(&shape, COPIES) > SCRATCH
        {
            return;
        }
        let mut params = [0.0f32; PARAMS];
        if feudal::init(
            &shape,
            &mut params,
            &mut Rng::stream(self.seed, 0, Purpose::INIT),
        )
        .is_err()
        {
            return;
        }
        let mut env_cfg = pen::env::Config::two_player(pen::Preset::Default);
        env_cfg.start_jitter = 1.0;
        let Ok(env) = pen::Env::new(env_cfg) else {
            return;
        };
        let mut arenas: [Arena; WORKERS * COPIES] = core::array::from_fn(|k| {
            Arena::new(
                env.clone(),
                crate::rng::copy_root(self.seed, k as u64),
                Sides::Both.learner(k % COPIES),
                Bot::Atul,
            )
        });
        let mut memory = [Memory::new(&shape); WORKERS * COPIES];
        let (mut m, mut v) = ([0.0f32; PARAMS], [0.0f32; PARAMS]);
        let mut work = [0.0f32; WORK];
        let Ok(adam) = adam::Adam::new(adam::Config::TORCH, &mut m, &mut v) else {
            return;
        };
        let Ok(mut learner) = lf::Learner::new(cfg, shape, adam, &mut work) else {
            return;
        };
        let settings = tf::Settings {
            shape,
            ppo: cfg,
            gae: gae::Config {
                truncation: gae::Truncation::Bootstrap,
                ..gae::Config::PEN
            },
            reward_scale: 0.01,
            copies: COPIES,
        };
        let mut shuffle = Rng::stream(self.seed, 0, Purpose::EXPLORE);
        let (mut obs, mut actions) = ([0.0f32; N * 12], [0u32; N * 3]);
        let (mut logp, mut values, mut rewards) = ([0.0f32; N], [0.0f32; N], [0.0f32; N]);
        let (mut terminated, mut truncated) = ([0u8; N], [0u8; N]);
        let (mut final_values, mut last_values) = ([0.0f32; N], [0.0f32; WORKERS * COPIES]);
        let (mut adv, mut ret) = ([0.0f32; N], [0.0f32; N]);
        let (mut scratch, mut indices) = ([0.0f32; SCRATCH], [0u32; N]);
        let (mut goals, mut slices) = ([0.0f32; N * G], [0.0f32; N * G]);
        let (mut slice_logp, mut m_values, mut m_final) = ([0.0f32; N], [0.0f32; N], [0.0f32; N]);
        let mut m_last = [0.0f32; WORKERS * COPIES];
        let (mut intrinsic, mut m_adv, mut m_ret) = ([0.0f32; N], [0.0f32; N], [0.0f32; N]);
        sink(Record::Header(self.header(trace::digest_f32s(&params))));
        for t in 0..self.length {
            let mut storage = tp::Storage {
                obs: &mut obs,
                actions: &mut actions,
                logp: &mut logp,
                values: &mut values,
                rewards: &mut rewards,
                terminated: &mut terminated,
                truncated: &mut truncated,
                final_values: &mut final_values,
                last_values: &mut last_values,
                advantages: &mut adv,
                returns: &mut ret,
                scratch: &mut scratch[..WORKERS * tf::scratch_len(&shape, COPIES)],
                indices: &mut indices,
            };
            let mut extra = tf::ExtraStorage {
                goals: &mut goals,
                slices: &mut slices,
                slice_logp: &mut slice_logp,
                manager_values: &mut m_values,
                manager_final_values: &mut m_final,
                manager_last_values: &mut m_last,
                intrinsic: &mut intrinsic,
                manager_advantages: &mut m_adv,
                manager_returns: &mut m_ret,
            };
            let mut tallies = [Tally::default(); WORKERS];
            let opponents = [Opponent::Bot; WORKERS];
            let progress = t as f32 / self.length as f32;
            let Ok(s) = tf::update(
                &settings,
                &mut learner,
                &mut params,
                &mut shuffle,
                &mut arenas,
                &mut memory,
                &opponents,
                &mut storage,
                &mut extra,
                &mut tallies,
                progress,
                runner,
            ) else {
                return;
            };
            let mut all = Tally::default();
            for x in &tallies {
                all.add(x);
            }
            let n16 = |x: u32| x.min(u16::MAX as u32) as u16;
            let l = s.learner;
            let rec = StepRecord {
                t,
                actions: [
                    n16(all.games()),
                    n16(all.wins[0]),
                    n16(all.wins[1]),
                    n16(all.draws[0] + all.draws[1]),
                    n16(all.losses[0] + all.losses[1]),
                ]
                .into_iter()
                .collect(),
                rewards: [
                    l.worker.policy,
                    l.worker.value,
                    l.worker.entropy,
                    l.manager.policy,
                    l.manager.value,
                    l.manager.entropy,
                    l.worker.approx_kl + l.manager.approx_kl,
                    l.grad_norm,
                    s.intrinsic,
                ]
                .iter()
                .map(|x| x.to_bits())
                .collect(),
                status: 0,
                digest: trace::digest_f32s(&params),
                reset_seed: 0,
            };
            sink(Record::Step(&rec));
        }
    }
}

impl Scenario {
    /// The pitch DDQN + IRL scenario. Header: the initial parameters' digest. One record per
    /// training episode with `actions = [steps, outcome (0 goal, 1 conceded, 2 lost,
    /// 3 offside, 4 out, 5 truncated), updates, shots]`, `rewards` = the bits of the
    /// episode's mean basic return, learned-reward return, summed update losses, summed
    /// mean Q and last ε, `digest` = FNV-1a of the parameters after it. Then one record
    /// (`t = length`) for the projection: `actions` = each attacker's status after it (0
    /// running, 1 converged, 2 stalled, 3 cap) and the greedy roll-outs' goals,
    /// `rewards` = the bits of t(1) and t(2) per attacker, `digest` = FNV-1a of w(2) (the
    /// four attackers' in order). μ_E, μ(0) and μ(1) are each two episodes from the default
    /// start (seeds `derive_seed(seed, 100 + i)`, `200 + i`, `300 + i`).
    fn train_pitch_ddqn_irl(&self, sink: &mut impl FnMut(Record<'_>)) {
        use crate::learn::dqn::{self, Linear, Store};
        use crate::learn::irl::{self, History, Projection, Status};
        use crate::learn::{nstep, replay};
        use crate::pitch::features::{Expectations, FEATURES};
        use crate::policy::mlp;
        use crate::train::pitch::{self as tp, Memory, Progress, Settings, Start, Trainer};
        const K: usize = pitch::ATTACKERS;
        const PARAMS: usize = (61 + 1) * 8 + (8 + 1) * 12;
        const CAP: usize = 128;
        const B: usize = 8;
        const N: u32 = 4;
        const WORK: usize = 2_048;
        const ITERS: usize = 2;
        let Ok(shape) = mlp::Shape::new(61, &[8], 12) else {
            return;
        };
        let settings = Settings {
            shape,
            dqn: dqn::Config {
                batch: B as u32,
                lr: 1e-3,
                ..dqn::Config::PAPER
            },
            gamma: 0.99,
            n_step: N,
            warmup: 20,
            epsilon: Linear {
                start: 1.0,
                end: 0.1,
                steps: 150,
            },
            target_every: 25,
            update_every: 2,
            replay: replay::Config::SCHAUL,
            beta: Linear {
                start: 0.4,
                end: 1.0,
                steps: 300,
            },
            capacity: CAP as u32,
            keep: 0,
            supervision: 0.0,
        };
        let z = settings.sizes();
        if z.params != PARAMS || z.work > WORK || z.tree != 2 * CAP || z.ring_obs != K * 4 * 61 {
            return;
        }
        let Ok(mut env) = pitch::Env::new(pitch::env::Config::DEFAULT) else {
            return;
        };
        let gamma = settings.gamma;
        // μ_E: the scripted attack; μ(0): random play; two episodes each.
        let mut mu_e = Expectations::new();
        for i in 0..2 {
            env.reset(Rng::derive_seed(self.seed, 100 + i));
            let Ok((d, _)) =
                tp::discounted_episode(&mut env, gamma, |e| Ok(pitch::heuristic::actions(e)))
            else {
                return;
            };
            mu_e.add(&d);
        }
        let mu_e = mu_e.mean();
        let random = |env: &mut pitch::Env, params: Option<&[f32]>, base: u64| {
            let mut e = Expectations::new();
            let mut goals = 0;
            for i in 0..2 {
                let (one, g) = tp::feature_expectations(
                    env,
                    &shape,
                    params,
                    &[],
                    None,
                    Rng::derive_seed(self.seed, base + i),
                    gamma,
                )
                .ok()?;
                goals += g;
                let m = one.mean();
                let mut d = pitch::features::Discounted::new(1.0);
                d.push_features(&m);
                e.add(&d);
            }
            Some((e.mean(), goals))
        };
        let Some((mu_0, _)) = random(&mut env, None, 200) else {
            return;
        };
        let cfg = irl::Config {
            epsilon: 0.1,
            max_iters: ITERS as u32,
        };
        let mut hist = [[[0.0f32; ITERS * FEATURES]; 3]; K];
        let mut hist_t = [[0.0f32; ITERS]; K];
        let mut projections: [Option<Projection<'_>>; K] = [None, None, None, None];
        for (((p, h), t), (e, m0)) in projections
            .iter_mut()
            .zip(hist.iter_mut())
            .zip(hist_t.iter_mut())
            .zip(mu_e.iter().zip(&mu_0))
        {
            let [mu, bar, w] = h;
            let history = History {
                mu,
                mu_bar: bar,
                w,
                t,
            };
            *p = Projection::start(cfg, e, m0, history).ok();
        }
        let mut w = tp::NO_WEIGHTS;
        let mut t1 = [0.0f32; K];
        for k in 0..K {
            let Some(p) = &projections[k] else { return };
            w[k].copy_from_slice(p.w());
            t1[k] = p.t();
        }
        let w = tp::unit_weights(&w);
        // DDQN on R_basic + w(1)·φ.
        let (mut params, mut target) = ([0.0f32; PARAMS], [0.0f32; PARAMS]);
        let (mut m, mut v) = ([0.0f32; PARAMS], [0.0f32; PARAMS]);
        let mut work = [0.0f32; WORK];
        if tp::init(&shape, self.seed, &mut params, &mut target).is_err() {
            return;
        }
        sink(Record::Header(self.header(trace::digest_f32s(&params))));
        let (mut r_obs, mut r_next) = ([0.0f32; CAP * 61], [0.0f32; CAP * 61]);
        let (mut r_act, mut r_rew, mut r_done) = ([0u32; CAP], [0.0f32; CAP], [0u8; CAP]);
        let (mut r_disc, mut r_exp) = ([0.0f32; CAP], [0u32; CAP]);
        let (mut sum, mut min) = ([0.0f64; 2 * CAP], [0.0f64; 2 * CAP]);
        let mut ring_obs = [0.0f32; K * N as usize * 61];
        let (mut ring_act, mut ring_rew) = ([0u32; K * N as usize], [0.0f32; K * N as usize]);
        let mut ring_cur = [0u32; 2 * K];
        let (mut b_obs, mut b_next) = ([0.0f32; B * 61], [0.0f32; B * 61]);
        let (mut b_act, mut b_rew, mut b_done) = ([0u32; B], [0.0f32; B], [0u8; B]);
        let (mut b_disc, mut b_exp) = ([0.0f32; B], [0u32; B]);
        let (mut idx, mut wts, mut td) = ([0u32; B], [0.0f32; B], [0.0f32; B]);
        let memory = Memory {
            params: &mut params,
            target: &mut target,
            adam_m: &mut m,
            adam_v: &mut v,
            work: &mut work[..z.work],
            replay: Store {
                obs_dim: 61,
                obs: &mut r_obs,
                actions: &mut r_act,
                rewards: &mut r_rew,
                next_obs: &mut r_next,
                done: &mut r_done,
                discounts: &mut r_disc,
                expert: &mut r_exp,
            },
            sum: &mut sum,
            min: &mut min,
            ring: nstep::Storage {
                obs: &mut ring_obs,
                actions: &mut ring_act,
                rewards: &mut ring_rew,
                cursors: &mut ring_cur,
            },
            batch: Store {
                obs_dim: 61,
                obs: &mut b_obs,
                actions: &mut b_act,
                rewards: &mut b_rew,
                next_obs: &mut b_next,
                done: &mut b_done,
                discounts: &mut b_disc,
                expert: &mut b_exp,
            },
            indices: &mut idx,
            weights: &mut wts,
            td: &mut td,
            trace: None,
        };
        let Ok(mut trainer) = Trainer::new(settings, Progress::start(self.seed, &settings), memory)
        else {
            return;
        };
        for t in 0..self.length {
            let Ok(ep) = trainer.episode(&mut env, Start::Default, &w) else {
                return;
            };
            let outcome = match ep.outcome {
                Some(pitch::env::Outcome::Goal) => 0,
                Some(pitch::env::Outcome::Conceded) => 1,
                Some(pitch::env::Outcome::Lost) => 2,
                Some(pitch::env::Outcome::Offside) => 3,
                Some(pitch::env::Outcome::Out) => 4,
                _ => 5,
            };
            let n16 = |x: u32| x.min(u16::MAX as u32) as u16;
            let rec = StepRecord {
                t,
                actions: [n16(ep.steps), outcome, n16(ep.updates), n16(ep.shots)]
                    .into_iter()
                    .collect(),
                rewards: [
                    ep.basic_return,
                    ep.irl_return,
                    ep.loss_sum,
                    ep.q_sum,
                    ep.epsilon,
                ]
                .iter()
                .map(|x| x.to_bits())
                .collect(),
                status: 0,
                digest: trace::digest_f32s(trainer.params()),
                reset_seed: 0,
            };
            sink(Record::Step(&rec));
        }
        // μ(1) of the greedy network, one projection step per attacker.
        let Some((mu_1, goals)) = random(&mut env, Some(trainer.params()), 300) else {
            return;
        };
        let mut h = trace::Fnv64::new();
        let mut codes = [0u16; K + 1];
        let mut t2 = [0.0f32; K];
        for k in 0..K {
            let Some(p) = projections[k].as_mut() else {
                return;
            };
            let Ok(status) = p.step(&mu_1[k]) else {
                return;
            };
            codes[k] = match status {
                Status::Running => 0,
                Status::Converged => 1,
                Status::Stalled => 2,
                Status::Cap => 3,
            };
            t2[k] = p.t();
            h.f32s(p.w());
        }
        codes[K] = goals.min(u16::MAX as u32) as u16;
        let rec = StepRecord {
            t: self.length,
            actions: codes.into_iter().collect(),
            rewards: t1.iter().chain(&t2).map(|x| x.to_bits()).collect(),
            status: 0,
            digest: h.finish(),
            reset_seed: 0,
        };
        sink(Record::Step(&rec));
    }
}

/// Pen Football with blue played by the built-in bot `bot` ([`Versus`]).
fn pen_versus(cfg: pen::env::Config, bot: &str) -> Option<PenVersus> {
    let env = pen::Env::new(cfg).ok()?;
    Versus::new(env, Bot::from_name(bot)?, Seats::one(1)).ok()
}

/// A Pen Football agent's own-frame action (0..8) from a fixture actor.
fn pen_action(actor: PenActor, env: &pen::Env, agent: usize, rng: &mut Rng) -> u32 {
    let side = if agent == 0 {
        pen::Side::Red
    } else {
        pen::Side::Blue
    };
    match actor {
        PenActor::Random => rng.below(8),
        PenActor::Atul => {
            let mut o = [0.0f32; 12];
            env.game().observation_for(side, &mut o);
            pen::atul(&o).bits() as u32
        }
        PenActor::ScheduleA => {
            let t = env.ticks() + 1;
            let bits = match side {
                pen::Side::Red if (t / 15).is_multiple_of(2) => (7 * t + 3) % 8,
                pen::Side::Red => 2,
                pen::Side::Blue if (t / 20).is_multiple_of(2) => (5 * t + 1) % 8,
                pen::Side::Blue => 1,
            };
            let keys = pen::Keys::from_bits(bits as u8);
            match side {
                pen::Side::Red => keys.bits() as u32,
                pen::Side::Blue => keys.mirrored().bits() as u32,
            }
        }
    }
}

/// One item produced by [`Scenario::generate`].
#[derive(Debug)]
pub enum Record<'r> {
    /// The header (first).
    Header(Header),
    /// A step.
    Step(&'r StepRecord),
}

/// How a stored fixture disagrees with the replay.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mismatch {
    /// The file is unreadable.
    Decode(DecodeError),
    /// The header names another scenario, seed or length.
    Header,
    /// The state after the first reset differs.
    InitialDigest,
    /// Step `t` differs first in `field`.
    Step {
        /// Step index.
        t: u32,
        /// `actions`, `rewards`, `status`, `digest` or `reset_seed`.
        field: &'static str,
    },
}

impl core::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            Mismatch::Decode(e) => e.fmt(f),
            Mismatch::Header => f.write_str("header names another scenario, seed or length"),
            Mismatch::InitialDigest => f.write_str("state after the first reset differs"),
            Mismatch::Step { t, field } => write!(f, "step {t}: {field} differ"),
        }
    }
}

fn first_difference(got: &StepRecord, want: &StepRecord) -> Option<&'static str> {
    if got.t != want.t {
        Some("step indices")
    } else if got.actions != want.actions {
        Some("actions")
    } else if got.rewards != want.rewards {
        Some("rewards")
    } else if got.status != want.status {
        Some("status")
    } else if got.digest != want.digest {
        Some("digests")
    } else if got.reset_seed != want.reset_seed {
        Some("reset seeds")
    } else {
        None
    }
}
