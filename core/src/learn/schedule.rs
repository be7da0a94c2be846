//! The exploration schedule of Desai (2015):
//!
//! ```text
//! eps = 0.999
//! every N1 steps while eps > 0.1:  eps = eps - 0.001
//! every N2 steps once eps <= 0.1:  eps = 0.9 * eps
//! ```
//!
//! The paper does not give N1 and N2. The defaults here, N1 = 100 and N2 = 1,000 steps, take
//! the linear phase through 89,900 steps (a few thousand games on 6 x 8) and then decay by a
//! factor of ten every 22,000 steps. The linear phase is computed from an integer count, so
//! no rounding accumulates.

/// Schedule parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Epsilon {
    /// Starting epsilon (0.999).
    pub start: f32,
    /// Linear decrement (0.001).
    pub step: f32,
    /// Where the linear phase ends (0.1).
    pub knee: f32,
    /// Multiplicative factor after the knee (0.9).
    pub factor: f32,
    /// Steps between linear decrements (N1).
    pub linear_every: u32,
    /// Steps between multiplicative decays (N2).
    pub decay_every: u32,
}

impl Epsilon {
    /// The paper's shape with the defaults N1 = 100, N2 = 1,000.
    pub const PAPER: Epsilon = Epsilon {
        start: 0.999,
        step: 0.001,
        knee: 0.1,
        factor: 0.9,
        linear_every: 100,
        decay_every: 1_000,
    };

    /// Checks the schedule: every value finite, `start` and `knee` in [0, 1], a positive
    /// linear step, a factor in [0, 1), both intervals at least one step.
    pub fn validate(&self) -> Result<(), ScheduleError> {
        let unit = |v: f32| (0.0..=1.0).contains(&v);
        if !(unit(self.start) && unit(self.knee) && self.step > 0.0 && self.step <= 1.0) {
            return Err(ScheduleError::Values);
        }
        if !(0.0..1.0).contains(&self.factor) {
            return Err(ScheduleError::Factor);
        }
        if self.linear_every == 0 || self.decay_every == 0 {
            return Err(ScheduleError::Interval);
        }
        Ok(())
    }

    /// The number of linear decrements until epsilon reaches the knee (capped at a million,
    /// so that a tiny step cannot make it loop for long).
    fn linear_decrements(&self) -> u64 {
        let mut n_linear = 0u64;
        while self.start - n_linear as f32 * self.step > self.knee && n_linear < 1_000_000 {
            n_linear += 1;
        }
        n_linear
    }

    /// Epsilon after `steps` environment steps.
    ///
    /// ```
    /// use soccerlab_core::learn::schedule::Epsilon;
    /// let e = Epsilon::PAPER;
    /// assert_eq!(e.at(0), 0.999);
    /// assert!((e.at(100) - 0.998).abs() < 1e-6);
    /// assert!(e.at(200_000) < 0.1);
    /// ```
    pub fn at(&self, steps: u64) -> f32 {
        let every = self.linear_every.max(1) as u64;
        let n_linear = self.linear_decrements();
        let k = steps / every;
        if k < n_linear {
            return self.start - k as f32 * self.step;
        }
        let knee_eps = self.start - n_linear as f32 * self.step;
        let after = steps - n_linear * every;
        let decays = after / self.decay_every.max(1) as u64;
        let mut eps = knee_eps;
        let mut i = 0;
        // A factor below 1 takes any f32 down to a fixed point (0, or the smallest subnormal
        // when rounding keeps it there) within about 1,100 multiplications, so this loop is
        // short whatever `steps` is.
        while i < decays {
            let next = eps * self.factor;
            if next == eps {
                break;
            }
            eps = next;
            i += 1;
        }
        eps
    }
}

/// Why an exploration schedule was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScheduleError {
    /// `start`, `knee` or `step` outside [0, 1] (or not finite, or a zero step).
    Values,
    /// The decay factor is outside [0, 1).
    Factor,
    /// An interval of zero steps.
    Interval,
}

impl core::fmt::Display for ScheduleError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            ScheduleError::Values => {
                "epsilon start, knee and step must lie in [0, 1] (the step above 0)"
            }
            ScheduleError::Factor => "the epsilon decay factor must lie in [0, 1)",
            ScheduleError::Interval => "epsilon schedule intervals must be at least 1 step",
        })
    }
}

/// An [`Epsilon`] schedule evaluated incrementally, one call per step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tracker {
    schedule: Epsilon,
    steps: u64,
    eps: f32,
    n_linear: u64,
}

impl Tracker {
    /// A tracker at step 0.
    pub fn new(schedule: Epsilon) -> Tracker {
        Tracker::at_step(schedule, 0)
    }

    /// A tracker after `steps` steps, in time independent of `steps` (what a resumed run
    /// uses): the same epsilon, bit for bit, as `steps` calls of [`Tracker::tick`].
    pub fn at_step(schedule: Epsilon, steps: u64) -> Tracker {
        Tracker {
            schedule,
            steps,
            eps: schedule.at(steps),
            n_linear: schedule.linear_decrements(),
        }
    }

    /// Current epsilon.
    #[inline]
    pub fn epsilon(&self) -> f32 {
        self.eps
    }

    /// Steps counted so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Counts one step; the same values as [`Epsilon::at`] without its loop.
    #[inline]
    pub fn tick(&mut self) {
        self.steps = self.steps.saturating_add(1);
        let s = &self.schedule;
        let every = s.linear_every.max(1) as u64;
        if self.steps.is_multiple_of(every) {
            let k = self.steps / every;
            if k <= self.n_linear {
                self.eps = s.start - k as f32 * s.step;
                return;
            }
        }
        let linear_end = self.n_linear * every;
        if self.steps > linear_end
            && (self.steps - linear_end).is_multiple_of(s.decay_every.max(1) as u64)
        {
            self.eps *= s.factor;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tracker_agrees_with_closed_form() {
        let e = Epsilon {
            linear_every: 3,
            decay_every: 5,
            ..Epsilon::PAPER
        };
        let mut t = Tracker::new(e);
        for step in 1..5_000u64 {
            t.tick();
            assert_eq!(t.epsilon().to_bits(), e.at(step).to_bits(), "step {step}");
        }
    }

    #[test]
    fn a_tracker_resumed_at_any_step_continues_bit_for_bit() {
        let e = Epsilon {
            linear_every: 2,
            decay_every: 3,
            ..Epsilon::PAPER
        };
        let mut t = Tracker::new(e);
        for step in 1..4_000u64 {
            t.tick();
            let r = Tracker::at_step(e, step);
            assert_eq!(r.epsilon().to_bits(), t.epsilon().to_bits(), "step {step}");
            let (mut a, mut b) = (r, t);
            for _ in 0..7 {
                a.tick();
                b.tick();
            }
            assert_eq!(a.epsilon().to_bits(), b.epsilon().to_bits(), "step {step}");
        }
        // A huge step count resumes at once (the decay has long reached its fixed point).
        assert!(Tracker::at_step(Epsilon::PAPER, u64::MAX).epsilon() < 1e-40);
    }

    #[test]
    fn bad_schedules_are_refused() {
        assert!(Epsilon::PAPER.validate().is_ok());
        let bad = [
            Epsilon {
                linear_every: 0,
                ..Epsilon::PAPER
            },
            Epsilon {
                factor: 1.0,
                ..Epsilon::PAPER
            },
            Epsilon {
                start: f32::NAN,
                ..Epsilon::PAPER
            },
            Epsilon {
                step: 0.0,
                ..Epsilon::PAPER
            },
        ];
        for e in bad {
            assert!(e.validate().is_err(), "{e:?}");
        }
    }

    #[test]
    fn linear_phase_ends_at_the_knee_then_decays_by_ten_percent() {
        let e = Epsilon::PAPER;
        let knee = e.at(899 * 100);
        assert!((knee - 0.1).abs() < 1e-4, "{knee}");
        assert!((e.at(899 * 100 + 1_000) - 0.9 * knee).abs() < 1e-7);
    }
}
