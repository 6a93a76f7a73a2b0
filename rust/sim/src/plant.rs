//! The simulated motor (spec §7): what the drive really does, not what the controller
//! believes.
//!
//! State `(i_d, i_q, w_m, theta_e)`, the continuous dq model of paper eq. 1-3 with its own
//! parameters (Ld != Lq allowed) and `theta_e' = w_e = p w_m`:
//! ```text
//! Ld di_d/dt = u_d - Rs i_d + w_e Lq i_q
//! Lq di_q/dt = u_q - Rs i_q - w_e Ld i_d - w_e psi_f
//! J  dw_m/dt = T_e - B w_m - T_L,   T_e = 1.5 p (psi_f i_q + (Ld - Lq) i_d i_q)
//! ```
//! The inverter holds the alpha-beta voltage of the applied state over the period (or over
//! each piece between the leg edges of a period, `inverter.rs`), so in dq the voltage
//! rotates at `-w_e` inside it; the load torque is held over the period.
//!
//! Two integrators (this file defines their arithmetic; the Python tests check them
//! against `scipy.integrate.solve_ivp` and the energy balance, and the plain-Python oracle
//! in `tests/oracle/plant.py` repeats them operation for operation):
//! - free speed: classical RK4 with `substeps` steps per period on the state augmented with
//!   the dq voltage `(v_d, v_q)`, which obeys `v_d' = w_e v_q`, `v_q' = -w_e v_d`
//!   (`rk4.rs`, which also steps several drives in lock-step for the batch, [`Lanes`]);
//! - held speed (a dynamometer): with `w_e` constant, `(i_d, i_q, u_d, u_q, 1)` is linear
//!   and time-invariant, and one matrix exponential advances it a period exactly.
//!
//! The electrical angle is wrapped into `[0, 2 pi)` after every period.

use crate::expm::expm;
use crate::held::{apply, system, Exact};
use crate::rk4::Rk4;
use crate::transforms::Rotation;
use core::f64::consts::TAU;
use pmsm_fcs_core::{Error, MotorParams};

pub use crate::state::PlantState;

/// RK4 steps per period of the free-speed plant unless configured otherwise: at most
/// 5.4e-8 A of current error at ts = 50 us against the 1e-6 A required (measured against
/// `solve_ivp`; the error falls as `substeps^-4`).
pub const DEFAULT_SUBSTEPS: u32 = 4;
/// Upper bound of `substeps`: more than enough for any accuracy, and a typo of a huge
/// number fails at once instead of running for hours.
pub const MAX_SUBSTEPS: u32 = 1000;

/// `x mod m` into `[0, m)` for `m > 0`: the sign of `m`, `+0.0` for an exact multiple,
/// and `0.0` where a tiny negative `x` would round to `m` itself.
#[inline]
pub fn py_mod(x: f64, m: f64) -> f64 {
    let r = x % m;
    if r == 0.0 {
        0.0
    } else if r < 0.0 {
        let s = r + m;
        if s < m {
            s
        } else {
            0.0
        }
    } else {
        r
    }
}

/// Alpha-beta voltage of the eight states (spec §2) for `vdc`: the unit vector of each
/// state (`(2/3) (Sa - (Sb + Sc)/2)`, `(Sb - Sc) / sqrt 3`) times `vdc`. The plant's own
/// rounding of the table, which need not be the controller's.
pub fn voltages_ab(vdc: f64) -> [[f64; 2]; 8] {
    let scale_a = 2.0 / 3.0;
    let scale_b = 1.0 / 3f64.sqrt();
    pmsm_fcs_core::switching::STATES.map(|[sa, sb, sc]| {
        let u_a = scale_a * (sa as f64 - (sb + sc) as f64 * 0.5);
        let u_b = scale_b * (sb as f64 - sc as f64);
        [u_a * vdc, u_b * vdc]
    })
}

/// Electromagnetic torque of `motor` at `x`: `T_e = 1.5 p (psi_f i_q + (Ld - Lq) i_d i_q)`
/// (eq. 3).
#[inline]
pub fn torque(m: &MotorParams, x: &PlantState) -> f64 {
    1.5 * m.p as f64 * (m.psi_f * x.i_q + (m.ld - m.lq) * x.i_d * x.i_q)
}

#[derive(Clone, Copy, Debug)]
enum Integrator {
    Rk4(Rk4<1>),
    /// Rows i_d and i_q of `exp(A ts)` for `(i_d, i_q, u_d, u_q, 1)`, at speed `w_m`, and
    /// the closed form of those rows for pieces of any length (`held.rs`).
    Held {
        w_m: f64,
        rows: [[f64; 5]; 2],
        exact: Exact,
    },
}

/// One simulated PMSM with a two-level inverter (ideal, or with dead time), stepped a
/// period at a time.
#[derive(Clone, Copy, Debug)]
pub struct Plant {
    motor: MotorParams,
    ts: f64,
    voltages: [[f64; 2]; 8],
    integrator: Integrator,
    /// Dead time as a fraction of the period, `t_d / ts` (0: an ideal inverter).
    dead: f64,
}

impl Plant {
    /// The free-speed plant: RK4 with `substeps` steps per period `ts`.
    pub fn free(motor: MotorParams, ts: f64, substeps: u32) -> Result<Self, Error> {
        motor.validate()?;
        check_ts(ts)?;
        if substeps == 0 {
            return Err(Error::parameter("substeps", 0.0, "an integer >= 1"));
        }
        let rk4 = Rk4::new(&motor, substeps);
        Ok(Self {
            motor,
            ts,
            voltages: voltages_ab(motor.vdc),
            integrator: Integrator::Rk4(rk4),
            dead: 0.0,
        })
    }

    /// The held-speed plant (a dynamometer keeps `w_m`): exact stepping of the currents;
    /// the load torque is ignored.
    pub fn held_speed(motor: MotorParams, ts: f64, w_m: f64) -> Result<Self, Error> {
        motor.validate()?;
        check_ts(ts)?;
        if !w_m.is_finite() {
            return Err(Error::parameter("w_m", w_m, "a finite number"));
        }
        let w_e = motor.p as f64 * w_m;
        let a = system(&motor, w_e);
        let phi = expm(&a.map(|row| row.map(|x| x * ts)));
        Ok(Self {
            motor,
            ts,
            voltages: voltages_ab(motor.vdc),
            integrator: Integrator::Held {
                w_m,
                rows: [phi[0], phi[1]],
                exact: Exact::new(&motor, w_e),
            },
            dead: 0.0,
        })
    }

    /// This plant with an inverter dead time `t_d` [s] per leg transition (`0 <= t_d <
    /// ts`; 0 is the ideal inverter): each gate edge is delayed by `t_d` or not at all,
    /// by the sign of the phase current (`inverter.rs`, [`Plant::step_gates`]).
    pub fn with_dead_time(self, t_d: f64) -> Result<Self, Error> {
        if !(t_d.is_finite() && t_d >= 0.0 && t_d < self.ts) {
            return Err(Error::parameter(
                "dead_time",
                t_d,
                "a finite number >= 0 and below the period ts",
            ));
        }
        Ok(Self {
            dead: t_d / self.ts,
            ..self
        })
    }

    /// The dead time [s].
    pub fn dead_time(&self) -> f64 {
        self.dead * self.ts
    }

    pub fn motor(&self) -> &MotorParams {
        &self.motor
    }

    pub fn ts(&self) -> f64 {
        self.ts
    }

    /// The imposed speed of a held-speed plant, `None` for a free one.
    pub fn held_w_m(&self) -> Option<f64> {
        match self.integrator {
            Integrator::Held { w_m, .. } => Some(w_m),
            Integrator::Rk4(_) => None,
        }
    }

    /// Electromagnetic torque `T_e = 1.5 p (psi_f i_q + (Ld - Lq) i_d i_q)` (eq. 3).
    #[inline]
    pub fn torque(&self, x: &PlantState) -> f64 {
        torque(&self.motor, x)
    }

    /// The dq voltage of `state` (0..=7, taken mod 8) at the rotor angle `r`: the
    /// alpha-beta vector held over the period, seen from the rotor at its start.
    #[inline(always)]
    fn v_dq(&self, r: Rotation, state: u8) -> (f64, f64) {
        let [u_a, u_b] = self.voltages[(state & 7) as usize];
        r.ab_to_dq(u_a, u_b)
    }

    /// Advances `x` by one period with switching state `state` (0..=7, taken mod 8)
    /// held in alpha-beta and the load torque `t_l` [N m] held.
    #[inline]
    pub fn step(&self, x: &mut PlantState, state: u8, t_l: f64) {
        self.step_at(x, Rotation::new(x.theta_e), state, t_l);
    }

    /// Advances `x` by one period with the alpha-beta voltage `(u_a, u_b)` [V] held and
    /// the load torque `t_l` [N m] held (any voltage, not only the eight states').
    #[inline]
    pub fn step_voltage(&self, x: &mut PlantState, u_a: f64, u_b: f64, t_l: f64) {
        let (v_d, v_q) = Rotation::new(x.theta_e).ab_to_dq(u_a, u_b);
        self.advance(x, v_d, v_q, t_l);
    }

    /// The alpha-beta voltages of the eight states at this plant's `vdc`.
    pub fn voltages(&self) -> &[[f64; 2]; 8] {
        &self.voltages
    }

    /// The time derivative of `(i_d, i_q, w_m, theta_e)` at `x` with the alpha-beta
    /// voltage `(u_a, u_b)` and load `t_l` (paper eq. 1-3 with `theta_e' = p w_m`), as the
    /// free-speed integrator evaluates it (the held-speed plant's `w_m' = 0` aside).
    pub fn derivative(&self, x: &PlantState, u_a: f64, u_b: f64, t_l: f64) -> [f64; 4] {
        let (v_d, v_q) = Rotation::new(x.theta_e).ab_to_dq(u_a, u_b);
        Rk4::new(&self.motor, 1).derivative(x, v_d, v_q, t_l)
    }

    /// [`Plant::step`] with the rotation of `x.theta_e` already at hand.
    #[inline]
    pub(crate) fn step_at(&self, x: &mut PlantState, r: Rotation, state: u8, t_l: f64) {
        let (v_d, v_q) = self.v_dq(r, state);
        self.advance(x, v_d, v_q, t_l);
    }

    /// One period from the dq voltage `(v_d, v_q)` at its start (the alpha-beta vector
    /// held, seen from the rotor), then the angle wrapped.
    #[inline(always)]
    fn advance(&self, x: &mut PlantState, v_d: f64, v_q: f64, t_l: f64) {
        match &self.integrator {
            Integrator::Rk4(c) => {
                let mut xs = [*x];
                c.step(&mut xs, [v_d], [v_q], self.ts, &[t_l]);
                *x = xs[0];
            }
            Integrator::Held { w_m, rows, .. } => {
                (x.i_d, x.i_q) = apply(rows, x.i_d, x.i_q, v_d, v_q);
                x.w_m = *w_m;
                x.theta_e += self.motor.p as f64 * w_m * self.ts;
            }
        }
        self.wrap(x);
    }

    /// The angle wrapped into `[0, 2 pi)`, as after every period.
    #[inline(always)]
    pub(crate) fn wrap(&self, x: &mut PlantState) {
        x.theta_e = py_mod(x.theta_e, TAU);
    }

    /// A piece of `tau` [s] (inside a period; the angle is not wrapped) with the
    /// alpha-beta voltage `u_ab` [V] and the load `t_l` held: exact at held speed
    /// (`held.rs`); RK4 otherwise, in `ceil(substeps tau / ts)` equal steps, so that no
    /// step is longer than the full period's.
    pub(crate) fn piece(&self, x: &mut PlantState, u_ab: [f64; 2], tau: f64, t_l: f64) {
        let (v_d, v_q) = Rotation::new(x.theta_e).ab_to_dq(u_ab[0], u_ab[1]);
        match &self.integrator {
            Integrator::Rk4(c) => {
                let mut short = *c;
                let steps = (c.substeps as f64 * tau / self.ts).ceil();
                short.substeps = (steps as u32).clamp(1, c.substeps);
                let mut xs = [*x];
                short.step(&mut xs, [v_d], [v_q], tau, &[t_l]);
                *x = xs[0];
            }
            Integrator::Held { w_m, exact, .. } => {
                (x.i_d, x.i_q) = apply(&exact.rows(tau), x.i_d, x.i_q, v_d, v_q);
                x.theta_e += self.motor.p as f64 * w_m * tau;
            }
        }
    }
}

/// L plants stepped in lock-step: each lane gives exactly what [`Plant::step`] gives,
/// but free-speed lanes with a common period and substeps share one RK4 pass, whose
/// independent chains the CPU overlaps (see `rk4.rs`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Lanes<const L: usize> {
    plants: [Plant; L],
    /// The lanes' RK4 constants side by side, when they can share a pass.
    rk4: Option<(Rk4<L>, f64)>,
}

impl<const L: usize> Lanes<L> {
    pub(crate) fn new(plants: [Plant; L]) -> Self {
        let ts = plants.first().map_or(0.0, |p| p.ts);
        let constants: Option<Vec<&Rk4<1>>> = plants
            .iter()
            .map(|p| match &p.integrator {
                Integrator::Rk4(c) if p.ts == ts => Some(c),
                _ => None,
            })
            .collect();
        let rk4 = constants
            .and_then(|c| <[&Rk4<1>; L]>::try_from(c).ok())
            .and_then(Rk4::gather)
            .map(|c| (c, ts));
        Self { plants, rk4 }
    }

    pub(crate) fn plant(&self, lane: usize) -> &Plant {
        &self.plants[lane]
    }

    /// Advances every lane by one period with the alpha-beta voltage `u[l]` held, as
    /// `plants[l].step_voltage(&mut x[l], u[l][0], u[l][1], t_l[l])` would; `r[l]` is the
    /// rotation of `x[l].theta_e`.
    #[inline]
    pub(crate) fn step(
        &self,
        x: &mut [PlantState; L],
        r: &[Rotation; L],
        u: &[[f64; 2]; L],
        t_l: &[f64; L],
    ) {
        let Some((rk4, ts)) = &self.rk4 else {
            for l in 0..L {
                let (v_d, v_q) = r[l].ab_to_dq(u[l][0], u[l][1]);
                self.plants[l].advance(&mut x[l], v_d, v_q, t_l[l]);
            }
            return;
        };
        let mut v_d = [0.0; L];
        let mut v_q = [0.0; L];
        for l in 0..L {
            (v_d[l], v_q[l]) = r[l].ab_to_dq(u[l][0], u[l][1]);
        }
        rk4.step(x, v_d, v_q, *ts, t_l);
        for s in x.iter_mut() {
            s.theta_e = py_mod(s.theta_e, TAU);
        }
    }
}

fn check_ts(ts: f64) -> Result<(), Error> {
    if ts.is_finite() && ts > 0.0 {
        Ok(())
    } else {
        Err(Error::parameter("ts", ts, "a finite number > 0"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn voltages_follow_spec_2() {
        let v = voltages_ab(300.0);
        assert_eq!(v[0], [0.0, 0.0]);
        assert_eq!(v[7], [0.0, 0.0]);
        assert!((v[1][0] - 200.0).abs() < 1e-12 && v[1][1] == 0.0);
        assert!((v[3][0] + 100.0).abs() < 1e-12);
        assert!((v[3][1] - 300.0 / 3f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn angles_wrap_into_zero_to_tau() {
        assert_eq!(py_mod(-0.5, TAU), TAU - 0.5);
        assert_eq!(py_mod(TAU, TAU), 0.0);
        assert!(py_mod(-TAU, TAU).is_sign_positive());
        assert_eq!(py_mod(1.0, TAU), 1.0);
        // -1e-300 + TAU rounds to TAU: 0 instead, so the result stays below TAU.
        assert_eq!(py_mod(-1e-300, TAU), 0.0);
        assert!(py_mod(-1e-12, TAU) < TAU);
    }

    #[test]
    fn held_and_free_plants_agree_at_constant_speed() {
        // With J huge the RK4 plant barely changes speed, so both integrate the same
        // linear current dynamics; RK4's error at 4 substeps is far below 1e-6 A.
        let motor = MotorParams {
            j: 1e12,
            ..MotorParams::paper()
        };
        let w_m = 100.0;
        let held = Plant::held_speed(motor, 30e-6, w_m).unwrap();
        let free = Plant::free(motor, 30e-6, 4).unwrap();
        let mut a = PlantState {
            w_m,
            theta_e: 0.3,
            ..Default::default()
        };
        let mut b = a;
        for k in 0..500u32 {
            let s = (k * 5 % 8) as u8;
            held.step(&mut a, s, 0.0);
            free.step(&mut b, s, 0.0);
        }
        assert!((a.i_d - b.i_d).abs() < 1e-7, "{a:?} {b:?}");
        assert!((a.i_q - b.i_q).abs() < 1e-7, "{a:?} {b:?}");
        assert!((a.theta_e - b.theta_e).abs() < 1e-9);
        assert!(
            a.i_d.abs() + a.i_q.abs() > 1.0,
            "the test drove some current"
        );
    }

    #[test]
    fn zero_vector_at_standstill_decays_the_current() {
        // u = 0, w = 0: di/dt = -Rs/L i, so i(ts) = i(0) exp(-Rs ts / L).
        let motor = MotorParams::paper();
        let plant = Plant::held_speed(motor, 30e-6, 0.0).unwrap();
        let mut x = PlantState {
            i_d: 2.0,
            i_q: -3.0,
            ..Default::default()
        };
        plant.step(&mut x, 7, 0.0);
        let decay = (-motor.rs * 30e-6 / motor.ld).exp();
        assert!((x.i_d - 2.0 * decay).abs() < 1e-14);
        assert!((x.i_q + 3.0 * decay).abs() < 1e-14);
    }

    #[test]
    fn rejects_bad_parameters() {
        let m = MotorParams::paper();
        assert!(Plant::free(m, 0.0, 4).is_err());
        assert!(Plant::free(m, 30e-6, 0).is_err());
        assert!(Plant::held_speed(m, 30e-6, f64::NAN).is_err());
        assert!(Plant::free(MotorParams { ld: -1.0, ..m }, 30e-6, 4).is_err());
    }
}
