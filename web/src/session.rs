//! One game as the page plays it: the core's two-player Pen Football environment and, per
//! side, either a person (whose keys the page passes in) or an agent (a built-in bot, or an
//! MLP or feudal network over borrowed parameters) acting through the core's [`Policy`]
//! trait.
//!
//! A tick is [`Session::act`] for every agent seat, on the state before the tick, then one
//! [`Session::step`] with both actions: the moves are simultaneous, exactly as
//! [`soccerlab_core::policy::Versus`] plays a seated policy (a test checks the two agree
//! digest for digest). `Versus` itself is not used because a page switches between zero,
//! one and two agent seats, and `Versus` refuses a mask that takes none or all of them.
//!
//! Actions are the environment's: own-frame bits (1 left, 2 right, 4 jump, toward the side's
//! own attacking direction), so a fixture's actions replay unchanged; the page mirrors a
//! person's arrow keys for blue. Nothing here allocates.

use crate::slpol::Network;
use soccerlab_core::env::{Env as _, Status, StepError};
use soccerlab_core::pen::{self, Preset, env::Config};
use soccerlab_core::policy::dist::Heads;
use soccerlab_core::policy::feudal::{self, Feudal};
use soccerlab_core::policy::net::{Mode, Net, NetError};
use soccerlab_core::policy::pen::Bot;
use soccerlab_core::policy::{self, Policy, Uniform};

/// Who plays a side.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Controller {
    /// A person: the page passes the keys.
    Human,
    /// `DummyPolicy`: no key.
    Dummy,
    /// Three uniform bits per tick from the seat's stream.
    Random,
    /// The baseline bot `atulPolicy`.
    Atul,
    /// The loaded network, most likely action of every head.
    NetGreedy,
    /// The loaded network, actions drawn from its heads (the seat's stream).
    NetSample,
}

impl Controller {
    /// The controller of an export code (0 human, 1 dummy, 2 random, 3 atul, 4 network
    /// greedy, 5 network sampling).
    pub const fn from_code(code: u32) -> Option<Controller> {
        match code {
            0 => Some(Controller::Human),
            1 => Some(Controller::Dummy),
            2 => Some(Controller::Random),
            3 => Some(Controller::Atul),
            4 => Some(Controller::NetGreedy),
            5 => Some(Controller::NetSample),
            _ => None,
        }
    }

    /// Every controller's name, in code order (what the page's game records use).
    pub const NAMES: [&'static str; 6] = ["human", "dummy", "random", "atul", "greedy", "sample"];

    /// The controller of a name ([`Controller::NAMES`]).
    pub fn from_name(name: &str) -> Option<Controller> {
        let k = Controller::NAMES.iter().position(|n| *n == name)?;
        Controller::from_code(k as u32)
    }

    /// Whether it plays the loaded network.
    pub const fn is_net(self) -> bool {
        matches!(self, Controller::NetGreedy | Controller::NetSample)
    }
}

/// An agent in a seat.
// The feudal variant carries its goal window (about 6 KB): with no allocator there is no
// box to move it into, and a game holds only two seats, in a static.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum Agent<'p> {
    /// A built-in bot.
    Bot(Bot),
    /// An MLP over borrowed parameters.
    Net(Net<&'p [f32]>),
    /// A feudal network over borrowed parameters (its goal window restarts every episode).
    Feudal(Feudal<&'p [f32]>),
}

impl<'p> Policy<pen::Env> for Agent<'p> {
    fn act(&mut self, env: &pen::Env, agent: usize) -> u32 {
        match self {
            Agent::Bot(b) => b.act(env, agent),
            Agent::Net(n) => n.act(env, agent),
            Agent::Feudal(n) => n.act(env, agent),
        }
    }

    fn reset(&mut self, rng: soccerlab_core::Rng) {
        match self {
            Agent::Bot(b) => Policy::<pen::Env>::reset(b, rng),
            Agent::Net(n) => Policy::<pen::Env>::reset(n, rng),
            Agent::Feudal(n) => Policy::<pen::Env>::reset(n, rng),
        }
    }

    fn rng(&self) -> Option<&soccerlab_core::Rng> {
        match self {
            Agent::Bot(b) => Policy::<pen::Env>::rng(b),
            Agent::Net(n) => Policy::<pen::Env>::rng(n),
            Agent::Feudal(n) => Policy::<pen::Env>::rng(n),
        }
    }
}

/// Why a seat could not be set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SeatError {
    /// Seats are 0 (red) and 1 (blue).
    NoSuchSeat,
    /// A network controller with no network loaded.
    NoNetwork,
    /// The MLP was refused.
    Net(NetError),
    /// The feudal network was refused.
    Feudal(feudal::Error),
}

impl core::fmt::Display for SeatError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            SeatError::NoSuchSeat => f.write_str("seats are 0 (red) and 1 (blue)"),
            SeatError::NoNetwork => f.write_str("no policy loaded"),
            SeatError::Net(e) => e.fmt(f),
            SeatError::Feudal(e) => e.fmt(f),
        }
    }
}

/// Episode rules of the page.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rules {
    /// The original's human game: first to 10 goals, cut at 1,800 ticks (60 s at 30 Hz),
    /// the clock running across goals.
    Match,
    /// Training and the fixtures: the first goal ends the episode (cut at 1,800 ticks).
    FirstGoal,
}

/// A game in progress (module docs).
#[derive(Clone, Debug)]
pub struct Session<'p> {
    env: pen::Env,
    seats: [Option<Agent<'p>>; 2],
    net: Option<(Network, &'p [f32])>,
    last: [u32; 2],
}

impl<'p> Session<'p> {
    /// Two people on `preset` with `rules`, reset with `seed`.
    pub fn new(preset: Preset, rules: Rules, seed: u64) -> Session<'p> {
        let mut cfg = Config::two_player(preset);
        cfg.end_on_goal = rules == Rules::FirstGoal;
        // A two-player configuration with the default ticks and no jitter always validates.
        let env = match pen::Env::new(cfg) {
            Ok(e) => e,
            Err(_) => unreachable!("the two-player configuration is valid"),
        };
        let mut s = Session {
            env,
            seats: [None, None],
            net: None,
            last: [0; 2],
        };
        s.reset(seed);
        s
    }

    /// The environment.
    pub fn env(&self) -> &pen::Env {
        &self.env
    }

    /// A new episode from `seed`; every agent gets its seat's stream of it.
    pub fn reset(&mut self, seed: u64) {
        self.env.reset(seed);
        for (k, seat) in self.seats.iter_mut().enumerate() {
            if let Some(a) = seat {
                a.reset(policy::stream(seed, k));
            }
        }
        self.last = [0; 2];
    }

    /// The network the `Net*` controllers play (checked when a seat takes it). Seats that
    /// played the previous network become human.
    pub fn set_network(&mut self, net: Option<(Network, &'p [f32])>) {
        self.net = net;
        for seat in &mut self.seats {
            if matches!(seat, Some(Agent::Net(_) | Agent::Feudal(_))) {
                *seat = None;
            }
        }
    }

    /// Puts `controller` in `seat` (0 red, 1 blue); an agent starts on the seat's stream of
    /// the current episode.
    pub fn set_seat(&mut self, seat: usize, controller: Controller) -> Result<(), SeatError> {
        if seat > 1 {
            return Err(SeatError::NoSuchSeat);
        }
        let net = |mode| -> Result<Agent<'p>, SeatError> {
            match self.net.ok_or(SeatError::NoNetwork)? {
                (Network::Mlp(shape), params) => Net::new(shape, Heads::PEN, params, mode)
                    .map(Agent::Net)
                    .map_err(SeatError::Net),
                (Network::Feudal(shape), params) => Feudal::new(shape, params, mode)
                    .map(Agent::Feudal)
                    .map_err(SeatError::Feudal),
            }
        };
        let mut agent = match controller {
            Controller::Human => None,
            Controller::Dummy => Some(Agent::Bot(Bot::Dummy)),
            Controller::Random => Some(Agent::Bot(Bot::Random(Uniform::new()))),
            Controller::Atul => Some(Agent::Bot(Bot::Atul)),
            Controller::NetGreedy => Some(net(Mode::Greedy)?),
            Controller::NetSample => Some(net(Mode::Sample)?),
        };
        if let Some(a) = &mut agent {
            a.reset(policy::stream(self.env.seed(), seat));
        }
        self.seats[seat] = agent;
        Ok(())
    }

    /// Whether `seat` is played by an agent.
    pub fn is_agent(&self, seat: usize) -> bool {
        matches!(self.seats.get(seat), Some(Some(_)))
    }

    /// The action the agent in `seat` chooses in the current state (it moves the agent's
    /// stream); `None` for a person's seat.
    pub fn act(&mut self, seat: usize) -> Option<u32> {
        let a = self.seats.get_mut(seat)?.as_mut()?;
        Some(a.act(&self.env, seat))
    }

    /// One tick with own-frame actions for red and blue.
    pub fn step(&mut self, red: u32, blue: u32) -> Result<Status, StepError> {
        let mut r = [0.0f32; 2];
        let st = self.env.step(&[red, blue], &mut r)?;
        self.last = [red, blue];
        Ok(st)
    }

    /// One tick: the agents act on the state before it, the people's actions are taken
    /// from `human` (ignored for agent seats). Returns the actions played.
    pub fn tick(&mut self, human: [u32; 2]) -> Result<(Status, [u32; 2]), StepError> {
        let mut a = human;
        for (k, slot) in a.iter_mut().enumerate() {
            if let Some(x) = self.act(k) {
                *slot = x;
            }
        }
        let st = self.step(a[0], a[1])?;
        Ok((st, a))
    }

    /// The actions of the last step.
    pub fn last_actions(&self) -> [u32; 2] {
        self.last
    }

    /// The environment's digest (the fixtures' digest: state, episode seed, streams).
    pub fn digest(&self) -> u64 {
        self.env.digest()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use soccerlab_core::fixture;
    use soccerlab_core::policy::{Seats, Versus};
    use soccerlab_core::trace;

    fn read(bytes: &[u8]) -> (Network, std::vec::Vec<f32>) {
        let mut p = std::vec![0.0f32; 1 << 16];
        let info = crate::slpol::read(bytes, &mut p).unwrap();
        p.truncate(info.params);
        (info.network, p)
    }

    fn shipped() -> (Network, std::vec::Vec<f32>) {
        read(include_bytes!("../agents/pen-64x64.slpol"))
    }

    #[test]
    fn an_agent_seat_plays_the_game_versus_plays() {
        let (net, params) = shipped();
        let Network::Mlp(shape) = net else {
            unreachable!()
        };
        for (controller, mode) in [
            (Controller::NetSample, Some(Mode::Sample)),
            (Controller::NetGreedy, Some(Mode::Greedy)),
            (Controller::Atul, None),
        ] {
            for preset in [Preset::Classic, Preset::Default] {
                let mut s = Session::new(preset, Rules::FirstGoal, 5);
                s.set_network(Some((net, &params)));
                s.set_seat(1, controller).unwrap();
                let inner = pen::Env::new(Config::two_player(preset)).unwrap();
                let agent = match mode {
                    Some(m) => Agent::Net(Net::new(shape, Heads::PEN, &params[..], m).unwrap()),
                    None => Agent::Bot(Bot::Atul),
                };
                let mut v = Versus::new(inner, agent, Seats::one(1)).unwrap();
                s.reset(5);
                v.reset(5);
                let mut rng = soccerlab_core::Rng::from_seed(3);
                let mut r = [0.0f32];
                for t in 0..3000 {
                    let red = rng.below(8);
                    let (st, _) = s.tick([red, 0]).unwrap();
                    let st2 = v.step(&[red], &mut r).unwrap();
                    assert_eq!(st, st2);
                    assert_eq!(s.digest(), v.inner().digest(), "tick {t}");
                    if st.done() {
                        let seed = 100 + t as u64;
                        s.reset(seed);
                        v.reset(seed);
                    }
                }
            }
        }
    }

    #[test]
    fn a_feudal_seat_plays_the_game_versus_plays() {
        let file = crate::slpol::tests::feudal_file(32, 8, 5, 1);
        let bytes = soccerlab_std::checkpoint::encode(crate::slpol::KIND, &file).unwrap();
        let (net, params) = read(&bytes);
        let Network::Feudal(shape) = net else {
            unreachable!()
        };
        for (controller, mode) in [
            (Controller::NetSample, Mode::Sample),
            (Controller::NetGreedy, Mode::Greedy),
        ] {
            let mut s = Session::new(Preset::Default, Rules::FirstGoal, 8);
            s.set_network(Some((net, &params)));
            s.set_seat(0, controller).unwrap();
            let inner = pen::Env::new(Config::two_player(Preset::Default)).unwrap();
            let agent = Feudal::new(shape, &params[..], mode).unwrap();
            let mut v = Versus::new(inner, agent, Seats::one(0)).unwrap();
            s.reset(8);
            v.reset(8);
            let mut rng = soccerlab_core::Rng::from_seed(4);
            let mut r = [0.0f32];
            for t in 0..2000 {
                let blue = rng.below(8);
                let (st, _) = s.tick([0, blue]).unwrap();
                assert_eq!(st, v.step(&[blue], &mut r).unwrap());
                assert_eq!(s.digest(), v.inner().digest(), "tick {t}");
                if st.done() {
                    s.reset(t as u64);
                    v.reset(t as u64);
                }
            }
        }
        // Loading another network makes the seats that played the old one human.
        let mut s = Session::new(Preset::Default, Rules::Match, 1);
        s.set_network(Some((net, &params)));
        s.set_seat(0, Controller::NetSample).unwrap();
        s.set_seat(1, Controller::Atul).unwrap();
        s.set_network(None);
        assert!(!s.is_agent(0) && s.is_agent(1));
        assert_eq!(
            s.set_seat(0, Controller::NetGreedy),
            Err(SeatError::NoNetwork)
        );
    }

    /// Replays the two-player fixtures' actions through a session: every digest matches the
    /// stored one (what the browser test does in the page).
    #[test]
    fn the_two_player_fixtures_replay_through_a_session() {
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures/pen/");
        for (name, preset) in [
            ("pen-classic-2p-schedule-a", Preset::Classic),
            ("pen-default-2p-random", Preset::Default),
            ("pen-classic-atul-vs-atul", Preset::Classic),
        ] {
            let bytes = std::fs::read(std::format!("{root}{name}.fix")).unwrap();
            let (h, mut rest) = trace::read_header(&bytes).unwrap();
            assert!(fixture::SCENARIOS.iter().any(|sc| sc.name == name));
            let mut s = Session::new(preset, Rules::FirstGoal, h.seed);
            assert_eq!(s.digest(), h.initial_digest, "{name}");
            for i in 0..h.steps {
                let (rec, r) = trace::read_step(rest, i).unwrap();
                rest = r;
                let st = s
                    .step(rec.actions[0] as u32, rec.actions[1] as u32)
                    .unwrap();
                assert_eq!(s.digest(), rec.digest, "{name} step {i}");
                if st.done() {
                    s.reset(rec.reset_seed);
                }
            }
        }
    }
}
