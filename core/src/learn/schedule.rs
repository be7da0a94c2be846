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
        // Number of decrements until eps <= knee.
        let mut n_linear = 0u64;
        while self.start - n_linear as f32 * self.step > self.knee && n_linear < 1_000_000 {
            n_linear += 1;
        }
        let k = steps / every;
        if k < n_linear {
            return self.start - k as f32 * self.step;
        }
        let knee_eps = self.start - n_linear as f32 * self.step;
        let after = steps - n_linear * every;
        let decays = after / self.decay_every.max(1) as u64;
        let mut eps = knee_eps;
        let mut i = 0;
        while i < decays && eps > 0.0 {
            eps *= self.factor;
            i += 1;
        }
        eps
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
        let mut n_linear = 0u64;
        while schedule.start - n_linear as f32 * schedule.step > schedule.knee
            && n_linear < 1_000_000
        {
            n_linear += 1;
        }
        Tracker {
            schedule,
            steps: 0,
            eps: schedule.start,
            n_linear,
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
        self.steps += 1;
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
    fn linear_phase_ends_at_the_knee_then_decays_by_ten_percent() {
        let e = Epsilon::PAPER;
        let knee = e.at(899 * 100);
        assert!((knee - 0.1).abs() < 1e-4, "{knee}");
        assert!((e.at(899 * 100 + 1_000) - 0.9 * knee).abs() < 1e-7);
    }
}
