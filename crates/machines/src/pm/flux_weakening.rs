//! Flux weakening of the PM machine of [`super`]: above the speed where
//! the stator voltage at the held ids reaches the inverter's limit, ids is
//! lowered to hold |vs| = vLimit, and beyond what the limit allows the
//! largest torque on the voltage circle is commanded (Krause, Wasynczuk,
//! Sudhoff 2002, section 15.8; the IMPACT summary, section 3); and the
//! torque whose flux-weakened point takes a given machine power, for the
//! DC-current controller.

use std::cell::OnceCell;

use fmu_runtime::Equation;

use super::search::{golden_max, illinois};
use super::{DqPoint, PmMachine};

/// What a flux-weakening controller commands.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FluxWeakeningPoint {
    pub point: DqPoint,
    /// The torque the point gives: the command, or the largest the voltage limit allows.
    pub torque_n_m: f64,
    /// id was moved below idCommand to hold |vs| = vLimit.
    pub flux_weakening: bool,
    /// The command was beyond the voltage limit; the largest torque it allows was commanded.
    pub torque_limited: bool,
}

/// Relative margin below vLimit of a flux-weakened point (see [`PmMachine::flux_weakening`]).
pub const VOLTAGE_MARGIN: f64 = 1e-12;

/// The voltage limit a flux-weakening point is put at: `v_limit` less the
/// [`VOLTAGE_MARGIN`].
#[inline]
fn inner_voltage_limit(v_limit: f64) -> f64 {
    v_limit * (1.0 - VOLTAGE_MARGIN)
}

impl PmMachine {
    /// |vs|^2 - vLimit^2 at the SFO point for `torque_n_m` with ids = `id_a`.
    #[inline]
    fn voltage_excess(&self, torque_n_m: f64, id_a: f64, omega_e: f64, v_limit: f64) -> f64 {
        let p = self.sfo(torque_n_m, id_a, omega_e);
        p.vq_v * p.vq_v + p.vd_v * p.vd_v - v_limit * v_limit
    }

    /// At ids = `id_a`, the iqs of the torque `sign` (+1 motoring, -1
    /// generating) that puts |vs| on vLimit: the larger (smaller) root of
    /// (rs^2 + c^2) iq^2 + 2 (rs a - b c) iq + a^2 + b^2 - vLimit^2 = 0 with
    /// a = we (Ld ids + lm), b = rs ids, c = we Lq; None if the voltage circle
    /// is out of reach at this ids.
    fn iq_on_voltage_limit(&self, id_a: f64, omega_e: f64, v_limit: f64, sign: f64) -> Option<f64> {
        let a = omega_e * (self.ld_h * id_a + self.magnet_flux_wb);
        let b = self.rs_ohm * id_a;
        let c = omega_e * self.lq_h;
        let qa = self.rs_ohm * self.rs_ohm + c * c;
        let qb = self.rs_ohm * a - b * c;
        let qc = a * a + b * b - v_limit * v_limit;
        let disc = qb * qb - qa * qc;
        (disc >= 0.0).then(|| (-qb + sign * disc.sqrt()) / qa)
    }

    /// The largest torque of sign `sign` the voltage limit allows at this
    /// speed (no current limit): max over ids in [-lm/Ld, `id_max`] of
    /// sign * dTe/diqs(ids) * iq_on_voltage_limit(ids), by golden section.
    pub fn torque_limit(&self, id_max: f64, omega_e: f64, v_limit: f64, sign: f64) -> (f64, DqPoint) {
        let torque_at = |id: f64| match self.iq_on_voltage_limit(id, omega_e, v_limit, sign) {
            Some(iq) if sign * iq > 0.0 => sign * self.torque(iq, id),
            _ => 0.0,
        };
        let id = golden_max(torque_at, self.id_floor().min(id_max), id_max);
        let iq = self.iq_on_voltage_limit(id, omega_e, v_limit, sign).filter(|iq| sign * iq > 0.0).unwrap_or(0.0);
        (self.torque(iq, id), self.voltages(iq, id, omega_e))
    }

    /// Stator flux orientation with flux weakening: ids = `id_command` while
    /// |vs| <= vLimit there; above, the ids in [-lm/Ld, id_command] nearest
    /// id_command with |vs| = vLimit (iqs giving the torque); beyond what
    /// the voltage limit allows, its largest torque of the command's sign.
    /// Bounded work: the ids of least |vs| (closed form for a non-salient
    /// machine, a golden-section search for a salient one), then one Illinois
    /// root search.
    pub fn flux_weakening(&self, torque_n_m: f64, id_command: f64, omega_e: f64, v_limit: f64) -> FluxWeakeningPoint {
        self.flux_weakening_within(torque_n_m, id_command, omega_e, v_limit, |sign, inner_limit| {
            self.torque_limit(id_command, omega_e, inner_limit, sign)
        })
    }

    /// [`Self::flux_weakening`] with the voltage limit's largest torque of a
    /// sign given by `limit(sign, inner_limit)`, so that a search calling it
    /// many times at one speed can find each limit once.
    fn flux_weakening_within(
        &self,
        torque_n_m: f64,
        id_command: f64,
        omega_e: f64,
        v_limit: f64,
        limit: impl Fn(f64, f64) -> (f64, DqPoint),
    ) -> FluxWeakeningPoint {
        let held = self.sfo(torque_n_m, id_command, omega_e);
        if held.voltage_magnitude_v() <= v_limit {
            return FluxWeakeningPoint { point: held, torque_n_m, flux_weakening: false, torque_limited: false };
        }
        // The point is put a relative 1e-12 inside the limit, so that the
        // converter, which compares |vs| with the same limit, never sees it
        // beyond by a rounding error.
        let v_limit = inner_voltage_limit(v_limit);
        let excess = |id: f64| self.voltage_excess(torque_n_m, id, omega_e, v_limit);
        let floor = self.id_floor().min(id_command);
        // The ids of least |vs| for this torque. Non-salient (Ld = Lq = L):
        // iqs does not depend on ids, and d|vs|^2/dids = 2 (we^2 L (L ids + lm)
        // + rs^2 ids) = 0 gives ids = -we^2 L lm / (we^2 L^2 + rs^2), just above
        // -lm / L, in closed form; salient: a golden-section search.
        let id_least = if self.ld_h == self.lq_h {
            let w2l = omega_e * omega_e * self.ld_h;
            (-w2l * self.magnet_flux_wb / (w2l * self.ld_h + self.rs_ohm * self.rs_ohm)).clamp(floor, id_command)
        } else {
            golden_max(|id| -excess(id), floor, id_command)
        };
        if excess(id_least) <= 0.0 {
            let id = illinois(excess, id_least, id_command);
            return FluxWeakeningPoint {
                point: self.sfo(torque_n_m, id, omega_e),
                torque_n_m,
                flux_weakening: true,
                torque_limited: false,
            };
        }
        let sign = if torque_n_m < 0.0 { -1.0 } else { 1.0 };
        let (torque, point) = limit(sign, v_limit);
        FluxWeakeningPoint { point, torque_n_m: torque, flux_weakening: true, torque_limited: true }
    }

    /// The torque whose flux-weakening point takes the machine power
    /// `power_w`, on the motoring branch, and whether it is reachable:
    /// P(T) = T wm + copper loss is convex in T with its least value (the
    /// most power the machine can give back) at T_e of the generating sign;
    /// the root lies between T = 0 and the voltage limit's torque on the
    /// side of the power's sign. Bounded: a golden-section search for T_e
    /// when generating, then one Illinois search.
    pub fn fw_torque_for_power(
        &self,
        power_w: f64,
        id_command: f64,
        shaft_speed_rad_s: f64,
        v_limit: f64,
    ) -> (f64, bool) {
        let w = shaft_speed_rad_s;
        let omega_e = self.electrical_speed(w);
        // The voltage limit's largest torque of each sign, found once here
        // (under the margin flux_weakening applies) rather than again at
        // every evaluation of the searches that lands beyond it.
        // Each is found when first needed (a point inside the limit needs neither).
        let inner_limit = inner_voltage_limit(v_limit);
        let (positive, negative) = (OnceCell::new(), OnceCell::new());
        let limit = |sign: f64| {
            let cell = if sign > 0.0 { &positive } else { &negative };
            *cell.get_or_init(|| self.torque_limit(id_command, omega_e, inner_limit, sign))
        };
        let residual = |t: f64| {
            let f = self.flux_weakening_within(t, id_command, omega_e, v_limit, |sign, v| {
                // The cached limits are at the same inner limit.
                debug_assert_eq!(v.to_bits(), inner_limit.to_bits());
                limit(sign)
            });
            f.torque_n_m * w + self.copper_loss(f.point.iq_a, f.point.id_a) - power_w
        };
        // The motoring side is the torque of the speed's sign.
        let motoring = if w < 0.0 { -1.0 } else { 1.0 };
        if residual(0.0) <= 0.0 {
            // More power than at zero torque: between 0 and the limit on the motoring side.
            let (t_max, _) = limit(motoring);
            if residual(t_max) < 0.0 {
                return (t_max, false);
            }
            return (illinois(residual, 0.0, t_max), true);
        }
        // Less power than at zero torque: the machine gives back power.
        let (t_min, _) = limit(-motoring);
        let t_e = golden_max(|t| -residual(t), t_min.min(0.0), t_min.max(0.0));
        if residual(t_e) > 0.0 {
            return (t_e, false);
        }
        (illinois(residual, t_e, 0.0), true)
    }
}

pub const EQ_FLUX_WEAKENING: Equation = Equation {
    text: "vLimit = modulationMax * bus.voltage / sqrt(3); while |vs| at ids = idCommand exceeds vLimit: the ids in \
           [-lambda_m/Ld, idCommand] nearest idCommand with |vs| = vLimit, iqs for the torque (golden-section search \
           for the ids of least |vs|, then an Illinois root search, both bounded); if even the least |vs| exceeds \
           vLimit, the largest torque on the voltage circle (rs^2 + c^2) iq^2 + 2 (rs a - b c) iq + a^2 + b^2 = \
           vLimit^2 (a = we (Ld ids + lambda_m), b = rs ids, c = we Lq) is commanded and torque.limited is set",
    source: "IMPACT summary section 3 (flux weakening: above the speed where the back EMF reaches its limit, ids goes negative \
             to hold it); Krause, Wasynczuk, Sudhoff 2002, section 15.8 (the voltage limit of the inverter-fed PM \
             machine); Kiefer (1953) golden section; Dowell and Jarratt, BIT 11 (1971) 168-174",
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pm::tests::motor;

    #[test]
    fn the_closed_form_least_voltage_ids_is_the_searched_one() {
        // Non-salient: the closed form against a golden-section search of |vs|^2.
        let m = motor();
        for (t, rpm) in [(300.0, 6000.0), (-150.0, 9000.0), (50.0, 4000.0)] {
            let we = m.electrical_speed(rpm * std::f64::consts::PI / 30.0);
            let v2 = |id: f64| {
                let p = m.sfo(t, id, we);
                p.vq_v * p.vq_v + p.vd_v * p.vd_v
            };
            let searched = golden_max(|id| -v2(id), m.id_floor(), 0.0);
            let w2l = we * we * m.ld_h;
            let closed = -w2l * m.magnet_flux_wb / (w2l * m.ld_h + m.rs_ohm * m.rs_ohm);
            assert!((searched - closed).abs() < 1e-6 * closed.abs(), "{searched} vs {closed}");
        }
    }
}
