//! The rule bases and membership functions of the formation method's three fuzzy controllers
//! (spec `formation.md` §7.2 Table 1, §8 Table 2, §9 Table 3), as data. The labels, universes
//! and set counts are sourced; every breakpoint and every table cell is the spec's
//! reconstruction (marked [R] there), tuned in its prototype.

use super::engine::{Defuzz, Mamdani, Rule, Variable, ANY, MAX_INPUTS, MAX_OUTPUTS, MAX_SETS};
use super::FuzzySet;
use crate::math::Real;

const PI: f64 = core::f64::consts::PI;

/// A variable of the tables: `(lo, hi, clamp, [(kind, corners)])` with a triangle given as
/// `[a, b, c, c]` and flagged `false`, a trapezoid as `[a, b, c, d]` flagged `true`.
type VariableData = (f64, f64, bool, &'static [(bool, [f64; 4])]);

/// One of the three tables: its inputs, outputs and rules.
struct Table {
    inputs: &'static [VariableData],
    outputs: &'static [VariableData],
    rules: &'static [([u8; MAX_INPUTS], [u8; MAX_OUTPUTS])],
}

const fn tri(a: f64, b: f64, c: f64) -> (bool, [f64; 4]) {
    (false, [a, b, c, c])
}

const fn trap(a: f64, b: f64, c: f64, d: f64) -> (bool, [f64; 4]) {
    (true, [a, b, c, d])
}

// Set indices, in the order of each variable's sets below.
/// Distance sets (TTC): Blizu (near), Srednje (medium), Daleko (far).
const BLIZU: u8 = 0;
const SREDNJE: u8 = 1;
const DALEKO: u8 = 2;
/// Viewing-angle sets (TTC), right to left: Nazad Desno, Napred Desno, Napred, Napred Levo,
/// Nazad Levo.
const NZD: u8 = 0;
const NPD: u8 = 1;
const NP: u8 = 2;
const NPL: u8 = 3;
const NZL: u8 = 4;
/// Speed sets: Nula, Srednje, Veliko.
const V_NU: u8 = 0;
const V_SR: u8 = 1;
const V_VE: u8 = 2;
/// Angular-velocity sets (TTC): Mnogo Negativna, Pola Negativna, Nula, Pola Pozitivna, Mnogo
/// Pozitivna.
const MN: u8 = 0;
const PN: u8 = 1;
const NU: u8 = 2;
const PP: u8 = 3;
const MP: u8 = 4;
/// Two-set distances (OAC, VAC): Blizu, Daleko.
const NEAR: u8 = 0;
const FAR: u8 = 1;
/// Bearing sets (OAC, VAC), right to left: Nazad Desno, Desno, Levo, Nazad Levo.
const B_NZD: u8 = 0;
const B_DE: u8 = 1;
const B_LE: u8 = 2;
const B_NZL: u8 = 3;
/// Avoidance outputs (OAC, VAC): Desno, Malo Desno, Nula, Malo Levo, Levo.
const DESNO: u8 = 0;
const MALO_DESNO: u8 = 1;
const NULA: u8 = 2;
const MALO_LEVO: u8 = 3;
const LEVO: u8 = 4;
/// Approach-speed sets (VAC): Negativna (receding), Srednja, Velika.
const NEG: u8 = 0;
const SRED: u8 = 1;
const VEL: u8 = 2;

/// The five avoidance output sets on [−1, 1].
const AVOID_OUT: VariableData = (
    -1.0,
    1.0,
    true,
    &[
        tri(-1.4, -1.0, -0.6),
        tri(-0.8, -0.4, 0.0),
        tri(-0.3, 0.0, 0.3),
        tri(0.0, 0.4, 0.8),
        tri(0.6, 1.0, 1.4),
    ],
);

/// §7.2: inputs `(d, α)`, outputs `(v_c, ω_c)`.
const TTC: Table = Table {
    inputs: &[
        (0.0, 1.0, true, &[trap(0.0, 0.0, 0.03, 0.10), tri(0.03, 0.10, 0.30), trap(0.10, 0.30, 1.0, 1.0)]),
        (
            -PI,
            PI,
            true,
            &[
                trap(-PI, -PI, -2.0, -1.2),
                tri(-2.0, -0.9, 0.0),
                tri(-0.5, 0.0, 0.5),
                tri(0.0, 0.9, 2.0),
                trap(1.2, 2.0, PI, PI),
            ],
        ),
    ],
    outputs: &[
        (0.0, 1.0, true, &[tri(-0.4, 0.0, 0.4), tri(0.1, 0.5, 0.9), tri(0.6, 1.0, 1.4)]),
        (
            -1.0,
            1.0,
            true,
            &[
                tri(-1.4, -1.0, -0.6),
                tri(-0.9, -0.5, -0.1),
                tri(-0.4, 0.0, 0.4),
                tri(0.1, 0.5, 0.9),
                tri(0.6, 1.0, 1.4),
            ],
        ),
    ],
    // Table 1, row by row (d), column by column (α): speed / angular velocity.
    rules: &[
        ([BLIZU, NZD, ANY], [V_NU, NU]),
        ([BLIZU, NPD, ANY], [V_NU, PN]),
        ([BLIZU, NP, ANY], [V_NU, NU]),
        ([BLIZU, NPL, ANY], [V_NU, PP]),
        ([BLIZU, NZL, ANY], [V_NU, NU]),
        ([SREDNJE, NZD, ANY], [V_NU, MN]),
        ([SREDNJE, NPD, ANY], [V_SR, PN]),
        ([SREDNJE, NP, ANY], [V_VE, NU]),
        ([SREDNJE, NPL, ANY], [V_SR, PP]),
        ([SREDNJE, NZL, ANY], [V_NU, MP]),
        ([DALEKO, NZD, ANY], [V_NU, MN]),
        ([DALEKO, NPD, ANY], [V_SR, MN]),
        ([DALEKO, NP, ANY], [V_VE, NU]),
        ([DALEKO, NPL, ANY], [V_SR, MP]),
        ([DALEKO, NZL, ANY], [V_NU, MP]),
    ],
};

/// §8: inputs `(d_TO, θ_TO)` (the bearing not clamped: an obstacle beyond ±2 rad fires no
/// rule), output `ω'_OAC`.
const OAC: Table = Table {
    inputs: &[
        (0.0, 1.0, true, &[trap(0.0, 0.0, 0.1, 0.4), trap(0.1, 0.4, 1.0, 1.0)]),
        (
            -2.0,
            2.0,
            false,
            &[
                tri(-2.0, -1.6, -1.2),
                trap(-1.6, -1.2, -0.05, 0.05),
                trap(-0.05, 0.05, 1.2, 1.6),
                tri(1.2, 1.6, 2.0),
            ],
        ),
    ],
    outputs: &[AVOID_OUT],
    // Table 2: an obstacle on the right turns the robot left, and the reverse.
    rules: &[
        ([NEAR, B_NZD, ANY], [MALO_LEVO, ANY]),
        ([NEAR, B_DE, ANY], [LEVO, ANY]),
        ([NEAR, B_LE, ANY], [DESNO, ANY]),
        ([NEAR, B_NZL, ANY], [MALO_DESNO, ANY]),
        ([FAR, B_NZD, ANY], [NULA, ANY]),
        ([FAR, B_DE, ANY], [MALO_LEVO, ANY]),
        ([FAR, B_LE, ANY], [MALO_DESNO, ANY]),
        ([FAR, B_NZL, ANY], [NULA, ANY]),
    ],
};

/// §9: inputs `(d_TV, v_ap, θ_TV)`, output `ω'_VAC`.
const VAC: Table = Table {
    inputs: &[
        (0.0, 1.0, true, &[trap(0.0, 0.0, 0.1, 0.4), trap(0.1, 0.4, 1.0, 1.0)]),
        (-1.5, 1.5, true, &[trap(-1.5, -1.5, -0.1, 0.0), tri(-0.1, 0.2, 0.5), trap(0.2, 0.5, 1.5, 1.5)]),
        (
            -PI,
            PI,
            true,
            &[
                trap(-PI, -PI, -2.0, -1.4),
                trap(-2.0, -1.4, -0.05, 0.05),
                trap(-0.05, 0.05, 1.4, 2.0),
                trap(1.4, 2.0, PI, PI),
            ],
        ),
    ],
    outputs: &[AVOID_OUT],
    // Table 3, rows (d_TV, v_ap), columns θ_TV.
    rules: &[
        ([NEAR, VEL, B_NZD], [NULA, ANY]),
        ([NEAR, VEL, B_DE], [LEVO, ANY]),
        ([NEAR, VEL, B_LE], [DESNO, ANY]),
        ([NEAR, VEL, B_NZL], [NULA, ANY]),
        ([NEAR, SRED, B_NZD], [NULA, ANY]),
        ([NEAR, SRED, B_DE], [LEVO, ANY]),
        ([NEAR, SRED, B_LE], [DESNO, ANY]),
        ([NEAR, SRED, B_NZL], [NULA, ANY]),
        ([NEAR, NEG, B_NZD], [NULA, ANY]),
        ([NEAR, NEG, B_DE], [MALO_LEVO, ANY]),
        ([NEAR, NEG, B_LE], [MALO_DESNO, ANY]),
        ([NEAR, NEG, B_NZL], [NULA, ANY]),
        ([FAR, VEL, B_NZD], [NULA, ANY]),
        ([FAR, VEL, B_DE], [MALO_LEVO, ANY]),
        ([FAR, VEL, B_LE], [MALO_DESNO, ANY]),
        ([FAR, VEL, B_NZL], [NULA, ANY]),
        ([FAR, SRED, B_NZD], [NULA, ANY]),
        ([FAR, SRED, B_DE], [MALO_LEVO, ANY]),
        ([FAR, SRED, B_LE], [MALO_DESNO, ANY]),
        ([FAR, SRED, B_NZL], [NULA, ANY]),
        ([FAR, NEG, B_NZD], [NULA, ANY]),
        ([FAR, NEG, B_DE], [NULA, ANY]),
        ([FAR, NEG, B_LE], [NULA, ANY]),
        ([FAR, NEG, B_NZL], [NULA, ANY]),
    ],
};

/// Which of the formation method's fuzzy controllers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum FormationTable {
    /// The fuzzy trajectory-tracking controller (§7.2): `(d, α) → (v_c, ω_c)`.
    Tracking,
    /// The obstacle-avoiding controller (§8): `(d_TO, θ_TO) → ω'_OAC`.
    ObstacleAvoiding,
    /// The vehicle-avoiding controller (§9): `(d_TV, v_ap, θ_TV) → ω'_VAC`.
    VehicleAvoiding,
}

impl FormationTable {
    /// The three, in the spec's order.
    pub const ALL: [Self; 3] = [Self::Tracking, Self::ObstacleAvoiding, Self::VehicleAvoiding];

    /// The engine of the table with the spec's defuzzification ([`Defuzz::default`]).
    pub fn engine<T: Real>(self) -> Mamdani<T> {
        self.build(Defuzz::default())
    }

    /// The engine of the table with `defuzz`.
    ///
    /// # Errors
    /// As [`Mamdani::with_defuzz`].
    pub fn engine_with<T: Real>(self, defuzz: Defuzz<T>) -> crate::error::Result<Mamdani<T>> {
        self.engine().with_defuzz(defuzz)
    }

    /// The engine from the table's constants (valid by construction: a test builds the same
    /// engine through [`Mamdani::new`]'s checks).
    fn build<T: Real>(self, defuzz: Defuzz<T>) -> Mamdani<T> {
        let table = match self {
            Self::Tracking => &TTC,
            Self::ObstacleAvoiding => &OAC,
            Self::VehicleAvoiding => &VAC,
        };
        let variable = |&(lo, hi, clamp, sets): &VariableData| {
            let mut all = [FuzzySet::tri(0.0, 0.5, 1.0); MAX_SETS];
            for (slot, &(trapezoid, [a, b, c, d])) in all.iter_mut().zip(sets) {
                *slot = if trapezoid { FuzzySet::trap(a, b, c, d) } else { FuzzySet::tri(a, b, c) };
            }
            Variable::from_parts(T::c(lo), T::c(hi), clamp, all, sets.len())
        };
        let mut rules =
            [Rule { when: [ANY; MAX_INPUTS], then: [ANY; MAX_OUTPUTS] }; super::engine::MAX_RULES];
        for (slot, &(when, then)) in rules.iter_mut().zip(table.rules) {
            *slot = Rule { when, then };
        }
        let inputs: [Variable<T>; MAX_INPUTS] =
            core::array::from_fn(|i| variable(table.inputs.get(i).unwrap_or(&table.inputs[0])));
        let outputs: [Variable<T>; MAX_OUTPUTS] =
            core::array::from_fn(|o| variable(table.outputs.get(o).unwrap_or(&table.outputs[0])));
        Mamdani::from_parts(
            inputs,
            table.inputs.len(),
            outputs,
            table.outputs.len(),
            rules,
            table.rules.len(),
            defuzz,
        )
    }
}
