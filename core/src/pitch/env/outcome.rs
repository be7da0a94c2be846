//! How an episode ends: [`Outcome`] (the table of the [`pitch::env`](super) docs, "Episode
//! end"), and [`End`], the same with the way the defence won the ball when it did
//! ([`Loss`]), which the environment classifies from its own events and the episode's last
//! kick ([`Kick`]) when the episode ends.
//!
//! | [`End`] | [`End::name`] | when |
//! |---|---|---|
//! | `Goal`, `Conceded`, `Offside`, `Out`, `Truncated` | as [`Outcome::name`] | the outcome of the same name |
//! | `Lost(Loss::Save)` | `save` | the keeper controls the ball while a shot is live (the step's events have `block` and the keeper owns the ball) |
//! | `Lost(Loss::Block)` | `block` | an outfield defender controls a live shot (`block`, another defender owns the ball) |
//! | `Lost(Loss::Tackle)` | `tackle` | the nearest defender takes the ball from the carrier's feet |
//! | `Lost(Loss::PassIntercepted)` | `interception of a pass` | a defender controls a loose ball, the episode's last kick a pass |
//! | `Lost(Loss::ShotIntercepted)` | `interception of a shot` | the same after a shot that is no longer live (deflected on its way) |
//! | `Lost(Loss::Intercepted)` | `interception` | the same with no kick in the episode |
//!
//! The detail beyond [`Outcome`] and the last kick are the episode's history: they never
//! change a step, and the digest (pinned by the fixtures) hashes only the [`Outcome`].

use crate::pitch::reward::Events;

/// How an episode ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Outcome {
    /// Goal scored.
    Goal,
    /// Own goal.
    Conceded,
    /// A defender has the ball.
    Lost,
    /// A pass reached an offside attacker.
    Offside,
    /// The ball left the pitch.
    Out,
    /// The step limit.
    Truncated,
}

impl Outcome {
    /// `goal`, `conceded`, `lost`, `offside`, `out`, `truncated`.
    pub const fn name(self) -> &'static str {
        match self {
            Outcome::Goal => "goal",
            Outcome::Conceded => "conceded",
            Outcome::Lost => "lost",
            Outcome::Offside => "offside",
            Outcome::Out => "out",
            Outcome::Truncated => "truncated",
        }
    }

    /// The code the digest hashes (1..=6).
    pub(super) const fn code(self) -> u8 {
        match self {
            Outcome::Goal => 1,
            Outcome::Conceded => 2,
            Outcome::Lost => 3,
            Outcome::Offside => 4,
            Outcome::Out => 5,
            Outcome::Truncated => 6,
        }
    }
}

/// The kind of a kick by the carrier.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kick {
    /// A short or high pass.
    Pass,
    /// A shot.
    Shot,
}

/// How the defence won the ball (the ways of [`Outcome::Lost`], module table).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Loss {
    /// The keeper held a live shot.
    Save,
    /// An outfield defender controlled a live shot.
    Block,
    /// Taken from the carrier.
    Tackle,
    /// A loose ball after a pass (the episode's last kick).
    PassIntercepted,
    /// A loose ball after a shot that is no longer live (deflected on its way).
    ShotIntercepted,
    /// A loose ball with no kick in the episode.
    Intercepted,
}

impl Loss {
    /// `save`, `block`, `tackle`, `interception of a pass`, `interception of a shot`,
    /// `interception`.
    pub const fn name(self) -> &'static str {
        match self {
            Loss::Save => "save",
            Loss::Block => "block",
            Loss::Tackle => "tackle",
            Loss::PassIntercepted => "interception of a pass",
            Loss::ShotIntercepted => "interception of a shot",
            Loss::Intercepted => "interception",
        }
    }

    /// The way the ball was lost in a step that ended with [`Outcome::Lost`]: `tackled` when
    /// the carrier lost it at his feet, else from the step's events (`block`: a live shot
    /// was controlled), who holds it now (`by_keeper`) and the episode's last kick.
    pub const fn classify(
        tackled: bool,
        ev: &Events,
        by_keeper: bool,
        last_kick: Option<Kick>,
    ) -> Loss {
        if ev.block {
            if by_keeper { Loss::Save } else { Loss::Block }
        } else if tackled {
            Loss::Tackle
        } else {
            match last_kick {
                Some(Kick::Pass) => Loss::PassIntercepted,
                Some(Kick::Shot) => Loss::ShotIntercepted,
                None => Loss::Intercepted,
            }
        }
    }
}

/// How an episode ended, with the way the ball was lost (module table).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum End {
    /// Goal scored.
    Goal,
    /// Own goal.
    Conceded,
    /// A defender has the ball, and how he got it.
    Lost(Loss),
    /// A pass reached an offside attacker.
    Offside,
    /// The ball left the pitch.
    Out,
    /// The step limit.
    Truncated,
}

impl End {
    /// The outcome (the loss's way dropped).
    pub const fn outcome(self) -> Outcome {
        match self {
            End::Goal => Outcome::Goal,
            End::Conceded => Outcome::Conceded,
            End::Lost(_) => Outcome::Lost,
            End::Offside => Outcome::Offside,
            End::Out => Outcome::Out,
            End::Truncated => Outcome::Truncated,
        }
    }

    /// The loss's name ([`Loss::name`]) for [`End::Lost`], else the outcome's
    /// ([`Outcome::name`]).
    pub const fn name(self) -> &'static str {
        match self {
            End::Lost(l) => l.name(),
            e => e.outcome().name(),
        }
    }

    /// The end of an episode whose outcome is `o`; `loss` gives the way for
    /// [`Outcome::Lost`].
    pub fn of(o: Outcome, loss: impl FnOnce() -> Loss) -> End {
        match o {
            Outcome::Goal => End::Goal,
            Outcome::Conceded => End::Conceded,
            Outcome::Lost => End::Lost(loss()),
            Outcome::Offside => End::Offside,
            Outcome::Out => End::Out,
            Outcome::Truncated => End::Truncated,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_outcomes_of_every_end() {
        let losses = [
            (Loss::Save, "save"),
            (Loss::Block, "block"),
            (Loss::Tackle, "tackle"),
            (Loss::PassIntercepted, "interception of a pass"),
            (Loss::ShotIntercepted, "interception of a shot"),
            (Loss::Intercepted, "interception"),
        ];
        for (l, n) in losses {
            assert_eq!(End::Lost(l).name(), n);
            assert_eq!(End::Lost(l).outcome(), Outcome::Lost);
        }
        for (e, n) in [
            (End::Goal, "goal"),
            (End::Conceded, "conceded"),
            (End::Offside, "offside"),
            (End::Out, "out"),
            (End::Truncated, "truncated"),
        ] {
            assert_eq!(e.name(), n);
            assert_eq!(End::of(e.outcome(), || unreachable!()), e);
        }
    }

    #[test]
    fn losses_are_classified_block_first_then_tackle_then_by_the_last_kick() {
        let block = Events {
            block: true,
            ..Events::default()
        };
        let none = Events::default();
        let c = Loss::classify;
        assert_eq!(c(false, &block, true, Some(Kick::Shot)), Loss::Save);
        assert_eq!(c(false, &block, false, Some(Kick::Shot)), Loss::Block);
        assert_eq!(c(true, &none, false, Some(Kick::Shot)), Loss::Tackle);
        assert_eq!(
            c(false, &none, false, Some(Kick::Pass)),
            Loss::PassIntercepted
        );
        assert_eq!(
            c(false, &none, true, Some(Kick::Shot)),
            Loss::ShotIntercepted
        );
        assert_eq!(c(false, &none, false, None), Loss::Intercepted);
    }
}
