//! What lies between the controller's track torques and the tracks on a
//! real robot: a transport delay (compute, a CAN or serial bus, the motor
//! driver's own cycle) and the motor's lag (its current loop and
//! electrical time constant). The controllers never see either; the
//! protocols put them in so that a tuning can be tried on the robot as it
//! is, not as its model says.

use std::collections::VecDeque;

/// A transport delay of whole controller periods and a first-order torque
/// lag, the same on both tracks. The default is the ideal actuator of the
/// paper's model: no delay, no lag.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Actuators {
    /// Controller periods from a torque's computation to the period it
    /// starts acting in: 0 acts at once (the ideal), 1 in the next period.
    pub delay: u32,
    /// Time constant of each motor's torque response (s): the torque
    /// follows the driver's command as `τ̇ = (τ_cmd − τ)/lag`. 0 for none.
    pub lag: f64,
}

impl Actuators {
    /// One sample of delay and a 15 ms motor lag: what a tracked robot's
    /// loop through a motor driver on a bus commonly has.
    #[must_use]
    pub fn typical() -> Self {
        Self {
            delay: 1,
            lag: 0.015,
        }
    }

    /// Whether this is the ideal actuator (no delay, no lag).
    #[must_use]
    pub fn is_ideal(&self) -> bool {
        self.delay == 0 && self.lag == 0.0
    }
}

/// The actuators' state in a run: the commands on their way, and the
/// torques acting now.
#[derive(Debug, Clone)]
pub(crate) struct ActuatorState {
    model: Actuators,
    pending: VecDeque<[f64; 2]>,
    acting: [f64; 2],
}

impl ActuatorState {
    /// At rest: nothing on its way, no torque acting.
    pub(crate) fn new(model: Actuators) -> Self {
        Self {
            model,
            pending: (0..model.delay).map(|_| [0.0; 2]).collect(),
            acting: [0.0; 2],
        }
    }

    /// This period's command in, the command that reaches the drivers this
    /// period out (the one of `delay` periods ago).
    pub(crate) fn command(&mut self, tracks: [f64; 2]) -> [f64; 2] {
        if self.model.delay == 0 {
            return tracks;
        }
        self.pending.push_back(tracks);
        self.pending.pop_front().unwrap_or(tracks)
    }

    /// The torques acting over the next integration step of `h` s under the
    /// drivers' command `target`: the lag's exact response over the step,
    /// taken at its middle (the command is held over the step).
    pub(crate) fn torques(&mut self, target: [f64; 2], h: f64) -> [f64; 2] {
        if self.model.lag <= 0.0 {
            return target;
        }
        let half = -(-0.5 * h / self.model.lag).exp_m1();
        let full = -(-h / self.model.lag).exp_m1();
        let mid = core::array::from_fn(|i| self.acting[i] + (target[i] - self.acting[i]) * half);
        for (acting, target) in self.acting.iter_mut().zip(target) {
            *acting += (target - *acting) * full;
        }
        mid
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec::Vec;

    #[test]
    fn the_ideal_actuator_passes_every_torque_unchanged() {
        let mut a = ActuatorState::new(Actuators::default());
        for t in [[1.0, -2.0], [0.3, 1e-300], [-7.0, 7.0]] {
            assert_eq!(a.torques(a.clone().command(t), 1e-4), t);
        }
    }

    #[test]
    fn a_delay_of_two_periods_passes_each_command_two_periods_late() {
        let mut a = ActuatorState::new(Actuators { delay: 2, lag: 0.0 });
        let out: Vec<[f64; 2]> = (1..=4).map(|k| a.command([f64::from(k); 2])).collect();
        assert_eq!(out, [[0.0; 2], [0.0; 2], [1.0; 2], [2.0; 2]]);
    }

    #[test]
    fn the_lag_follows_a_step_as_a_first_order_response() {
        let mut a = ActuatorState::new(Actuators {
            delay: 0,
            lag: 0.02,
        });
        let h = 1e-4;
        let mut tau = 0.0;
        for _ in 0..200 {
            tau = a.torques([1.0, -1.0], h)[0];
        }
        // after 20 ms less half a step: 1 − e^(−(0.02 − h/2)/0.02)
        let exact = 1.0 - (-(0.02 - h / 2.0) / 0.02_f64).exp();
        assert!((tau - exact).abs() < 1e-12, "{tau} against {exact}");
    }
}
