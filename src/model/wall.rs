//! The thick elastomer wall of a commercial muscle with embedded fibres (the `tube` family).
//!
//! ## Why a second wall model
//! The thesis prototypes are a braid over a thin butyl bladder that slides inside it: the bladder
//! has its own length, its hoop strain comes from the braid diameter and its axial strain from
//! the muscle length (5-2, 5-4, [`bladder`](super::bladder)). A commercial muscle such as the Festo
//! DMSP is a different construction: "a pressure-tight length of rubber hose, sheathed in
//! high-strength fibres" arranged in a rhombic grid and embedded in the rubber, with "no
//! mechanical parts moving against one another" (Festo, *Fluidic Muscle DMSP/MAS* catalogue; the
//! DMSP-10 has a 10 mm bore, chloroprene rubber with aramid fibres). Three things follow:
//!
//! 1. **The wall is thick** (a few mm around a 10 mm bore), so its hoop and axial stresses vary
//!    through the wall and its volume is not negligible (Tondu 2012, *Modelling of the McKibben
//!    artificial muscle: a review*, J. Intell. Mater. Syst. Struct. 23(3), which asks for the
//!    distinction between thin- and thick-walled inner tubes; Ball & Garcia 2016, *Effects of
//!    bladder geometry in pneumatic artificial muscles*, J. Med. Devices 10(4) 041001, whose
//!    thick-walled tube calculation turns the hoop stress into a reduction of the effective
//!    pressure).
//! 2. **The wall is bonded to the fibres** (fibre–wall coupling): the rubber follows the rhombic
//!    cells of the fibre net instead of sliding. A cell of fixed sides at braid angle θ has its
//!    circumferential side ∝ sin θ and its axial side ∝ cos θ, so at the fibre layer
//!
//!    λ_θ = sin θ / sin θ_r,   λ_z = cos θ / cos θ_r,
//!
//!    with θ_r the braid angle of the unstressed muscle. The wall is unstressed at its rest length
//!    `rest_length_m` (the nominal length of the muscle, where it is made): cos θ_r = L_w / L_y
//!    (4-2, the cylinder of the unpressurised muscle).
//! 3. **The rubber is a hyperelastic solid**, not a strip with a fitted polynomial: Mooney–Rivlin,
//!    W = C₁₀ (I₁ − 3) + C₀₁ (I₂ − 3) (Mooney 1940; as used for the McKibben bladder by Klute &
//!    Hannaford 2000, *Accounting for elastic energy storage in McKibben artificial muscle
//!    actuators*, J. Dyn. Syst. Meas. Control 122(2) 386), incompressible.
//!
//! ## The thick tube (inflation–extension, Rivlin 1949; Ogden, *Non-linear elastic
//! deformations*, 1984, §5.3)
//! Incompressibility with a uniform axial stretch maps a material circle of radius R (reference:
//! bore R_i, fibre layer R_f, outside R_o = R_f + cover) to
//!
//! r² = r_f² + (R² − R_f²) / λ_z,   λ_θ(R) = r / R,   λ_r = 1 / (λ_θ λ_z),
//!
//! where r_f = D / 2 is the fibre layer (the braid's middle-section diameter D). Mooney–Rivlin gives
//! the stress differences σ_i − σ_j = 2 (λ_i² − λ_j²)(C₁₀ + C₀₁ λ_k²). Radial equilibrium,
//! dσ_r/dr = (σ_θ − σ_r)/r, from the gas (σ_r = −P at the bore) to the free outside (σ_r = 0)
//! with the fibre layer taking the radial jump, and the axial balance of a cut through the middle
//! section give the force. With s = σ_θ − σ_r and z = σ_z − σ_r (functions of the stretches
//! only): inside the fibres σ_r = −P + ∫_{r_i}^r s dr'/r', outside σ_r = −∫_r^{r_o} s dr'/r'; the
//! hoop load the fibres carry per unit length is h = P r_i − ∫ σ_θ dr and their axial load
//! N T cos θ = 2π r_f h cot² θ (5-5, 5-9); the muscle force is
//! F = N T cos θ − P π r_i² + ∫ σ_z 2π r dr. Integrating the nested integrals by parts
//! (∫ I dr = [r I] − ∫ s dr, ∫ I r dr = [r² I / 2] − ½ ∫ s r dr) collapses both to
//!
//! F = (P − P_w) · π D² (2 cot² θ − 1) / 4 + N_w,
//!
//! P_w = ∫ (σ_θ − σ_r) dr / r,   N_w = π ∫ (2σ_z − σ_θ − σ_r) r dr   (over the whole wall),
//!
//! the classical inflation pressure and reduced axial force of a thick tube. P_w is the pressure
//! the wall consumes in stretching round (Ball & Garcia's effective-pressure reduction); N_w the
//! wall's own axial load (negative when the contracted wall is squeezed axially and pushes the
//! ends apart). The pressure acts on the fibre layer, not on the bore: the incompressible rubber
//! inside the fibres passes it on, which is why the gas volume change equals the change of the
//! volume inside the fibre layer. The unit test checks this force against the virtual work of
//! the same deformation, P dV_gas = −F dL + dW, i.e. F = −P dV_gas/dL + dW/dL (Chou &
//! Hannaford's principle with the wall's strain energy W, as Klute & Hannaford add it).
//!
//! The integrals run over the reference radius R (dr = R dR / (λ_z r)) by 12-point
//! Gauss–Legendre quadrature; the integrands are smooth (polynomials in λ over a wall of a few
//! mm), and the test compares with a 400-point rule.
//!
//! ## Shortcuts
//! - The wall terms are evaluated at the middle section, as the thesis does for its bladder; the
//!   rubber in the end cones adds none of its own.
//! - The fibres are inextensible (aramid, modulus ~100 GPa against ~1 MPa for the rubber).
//! - Strand-on-strand friction: the embedded fibres do not rub; the start value of the friction
//!   coefficient of the `tube` family is 0 (the force-based model's friction term stays available
//!   to a calibration that asks for it).

use super::{Braid, ModelError, in_range, positive};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The elastomer wall of a muscle whose fibres are embedded in it (the `[wall]` section of a
/// muscle TOML). Its presence selects the thick-tube model in the force-based model; the
/// `[bladder]` section then only sets the gas volume (bore = D − t_f − 2 t_b).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wall {
    /// Unstretched bore (inner diameter) of the tube, m.
    pub inner_diameter_m: f64,
    /// Rubber outside the fibre layer (radial thickness, unstretched), m.
    pub cover_m: f64,
    /// Muscle length at which the wall is unstressed (the nominal length), m.
    pub rest_length_m: f64,
    /// Mooney–Rivlin constant C₁₀, Pa.
    pub c10_pa: f64,
    /// Mooney–Rivlin constant C₀₁, Pa.
    pub c01_pa: f64,
}

/// Chloroprene rubber start values: shear modulus μ = 2 (C₁₀ + C₀₁) ≈ 1.2 MPa, from Gent's
/// relation E = 0.0981 (56 + 7.62 S) / (0.1375 (254 − 2.54 S)) MPa at an assumed Shore A 60
/// (E ≈ 3.6 MPa = 3 μ; Gent 1958, *On the relation between indentation hardness and Young's
/// modulus*, Trans. IRI 34), split C₀₁ / C₁₀ = 0.2, a common ratio for filled rubbers. Festo
/// publishes neither; a calibration fits them (`--fit wall_c10,wall_c01`).
pub const CHLOROPRENE_C10_PA: f64 = 0.5e6;
/// See [`CHLOROPRENE_C10_PA`].
pub const CHLOROPRENE_C01_PA: f64 = 0.1e6;

/// The wall's loads at one middle-section state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallLoads {
    /// Pressure consumed by the wall P_w = ∫ (σ_θ − σ_r) dr / r, Pa.
    pub pressure_pa: f64,
    /// Reduced axial force of the wall N_w = π ∫ (2σ_z − σ_θ − σ_r) r dr, N (positive pulls).
    pub axial_n: f64,
    /// Current bore diameter 2 r_i, m.
    pub bore_m: f64,
}

/// Gauss–Legendre nodes and weights on [−1, 1], 12 points (Abramowitz & Stegun Table 25.4).
const GL12: [(f64, f64); 6] = [
    (0.125_233_408_511_468_9, 0.249_147_045_813_402_8),
    (0.367_831_498_998_180_2, 0.233_492_536_538_354_8),
    (0.587_317_954_286_617_4, 0.203_167_426_723_065_9),
    (0.769_902_674_194_304_7, 0.160_078_328_543_346_2),
    (0.904_117_256_370_474_9, 0.106_939_325_995_318_4),
    (0.981_560_634_246_719_3, 0.047_175_336_386_511_8),
];

impl Wall {
    /// Check every field against its physical range, for a muscle with braid `b`.
    pub fn validate(&self, b: &Braid) -> Result<(), ModelError> {
        positive("wall.inner_diameter_m", self.inner_diameter_m)?;
        in_range("wall.cover_m", self.cover_m, 0.0, b.d90_m())?;
        positive("wall.c10_pa", self.c10_pa)?;
        in_range("wall.c01_pa", self.c01_pa, 0.0, f64::MAX)?;
        positive("wall.rest_length_m", self.rest_length_m)?;
        if self.rest_length_m >= b.fibre_length_m {
            return Err(ModelError::InvalidParameter {
                name: "wall.rest_length_m",
                value: self.rest_length_m,
                expected: format!(
                    "less than the fibre length L_y = {:.2} cm (cos θ_r = L_w / L_y, 4-2)",
                    b.fibre_length_m * 100.0
                ),
            });
        }
        let d_rest = self.rest_diameter_m(b);
        if self.inner_diameter_m >= d_rest {
            return Err(ModelError::InvalidParameter {
                name: "wall.inner_diameter_m",
                value: self.inner_diameter_m,
                expected: format!(
                    "less than the fibre layer's diameter at rest, {:.2} mm (the fibres lie in the \
                     wall, outside the bore)",
                    d_rest * 1e3
                ),
            });
        }
        Ok(())
    }

    /// (sin θ_r, cos θ_r) of the unstressed wall: cos θ_r = L_w / L_y.
    pub fn rest_angle(&self, b: &Braid) -> (f64, f64) {
        let c = self.rest_length_m / b.fibre_length_m;
        ((1.0 - c * c).max(0.0).sqrt(), c)
    }

    /// Diameter of the fibre layer of the unstressed wall, D_90 sin θ_r, m.
    pub fn rest_diameter_m(&self, b: &Braid) -> f64 {
        b.d90_m() * self.rest_angle(b).0
    }

    /// The wall's loads at middle-section braid angle θ (`sin`, `cos` of it) on braid `b`, by the
    /// 12-point Gauss–Legendre rule. NaN loads when the bore would close (r_i² ≤ 0).
    pub fn loads(&self, b: &Braid, sin: f64, cos: f64) -> WallLoads {
        self.loads_with(b, sin, cos, &GL12)
    }

    fn loads_with(&self, b: &Braid, sin: f64, cos: f64, rule: &[(f64, f64)]) -> WallLoads {
        let (sr, cr) = self.rest_angle(b);
        let d90 = b.d90_m();
        let lz = cos / cr;
        let rf = 0.5 * d90 * sin;
        let big_rf = 0.5 * d90 * sr;
        let big_ri = 0.5 * self.inner_diameter_m;
        let big_ro = big_rf + self.cover_m;
        let r2 = |big_r: f64| rf * rf + (big_r * big_r - big_rf * big_rf) / lz;
        let ri2 = r2(big_ri);
        if ri2 <= 0.0 || lz <= 0.0 {
            return WallLoads {
                pressure_pa: f64::NAN,
                axial_n: f64::NAN,
                bore_m: 0.0,
            };
        }
        let (c1, c2) = (self.c10_pa, self.c01_pa);
        let (half, mid) = (0.5 * (big_ro - big_ri), 0.5 * (big_ro + big_ri));
        let (mut pw, mut nw) = (0.0, 0.0);
        for &(x, w) in rule {
            for big_r in [mid - half * x, mid + half * x] {
                let rr = r2(big_r);
                let lt2 = rr / (big_r * big_r);
                let lr2 = 1.0 / (lt2 * lz * lz);
                let lz2 = lz * lz;
                let s = 2.0 * (lt2 - lr2) * (c1 + c2 * lz2); // σ_θ − σ_r
                let z = 2.0 * (lz2 - lr2) * (c1 + c2 * lt2); // σ_z − σ_r
                // dr = R dR / (λ_z r): ∫ s dr / r = ∫ s R dR / (λ_z r²); ∫ (2z − s) r dr = ∫ … R dR / λ_z.
                pw += w * half * s * big_r / (lz * rr);
                nw += w * half * (2.0 * z - s) * big_r / lz;
            }
        }
        WallLoads {
            pressure_pa: pw,
            axial_n: PI * nw,
            bore_m: 2.0 * ri2.sqrt(),
        }
    }

    /// Strain energy of the wall per unit reference length, J/m: 2π ∫ W(λ) R dR (test of the
    /// virtual-work identity).
    #[cfg(test)]
    fn energy_per_length(&self, b: &Braid, theta: f64) -> f64 {
        let (sr, cr) = self.rest_angle(b);
        let d90 = b.d90_m();
        let lz = theta.cos() / cr;
        let rf = 0.5 * d90 * theta.sin();
        let big_rf = 0.5 * d90 * sr;
        let (a, bo) = (0.5 * self.inner_diameter_m, big_rf + self.cover_m);
        let n = 400;
        let h = (bo - a) / n as f64;
        let mut e = 0.0;
        for k in 0..n {
            let big_r = a + (k as f64 + 0.5) * h;
            let rr = rf * rf + (big_r * big_r - big_rf * big_rf) / lz;
            let lt2 = rr / (big_r * big_r);
            let lr2 = 1.0 / (lt2 * lz * lz);
            let i1 = lt2 + lz * lz + lr2;
            let i2 = 1.0 / lt2 + 1.0 / (lz * lz) + 1.0 / lr2;
            let w = self.c10_pa * (i1 - 3.0) + self.c01_pa * (i2 - 3.0);
            e += 2.0 * PI * big_r * w * h;
        }
        e
    }
}

#[cfg(test)]
mod tests_support {
    pub use super::*;
    pub fn braid() -> Braid {
        Braid {
            fibre_length_m: 0.30,
            turns: 2.8,
            band_count: 40.0,
            band_width_m: 0.96e-3,
            thickness_m: 0.0,
            fibre_modulus_pa: 3e9,
            poisson_ratio: 0.4,
            friction_static: 0.0,
            friction_dynamic: 0.0,
        }
    }

    pub fn wall() -> Wall {
        Wall {
            inner_diameter_m: 0.010,
            cover_m: 0.001,
            rest_length_m: 0.25,
            c10_pa: CHLOROPRENE_C10_PA,
            c01_pa: CHLOROPRENE_C01_PA,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::tests_support::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    #[test]
    fn unstressed_at_rest() {
        let (b, w) = (braid(), wall());
        w.validate(&b).unwrap();
        let (s, c) = w.rest_angle(&b);
        let l = w.loads(&b, s, c);
        assert!(
            l.pressure_pa.abs() < 1e-6 && l.axial_n.abs() < 1e-9,
            "{l:?}"
        );
        assert_relative_eq!(l.bore_m, 0.010, epsilon = 1e-12);
    }

    #[test]
    fn the_force_is_the_virtual_work_of_the_wall_and_the_gas() {
        // Cylinder L = L_y cos θ: the gas's work P dV_gas goes into the load, −F dL, and the
        // wall, dW: F = −P dV_gas/dL + dW/dL (W = L_w · energy per reference length; dW/dL < 0
        // while contracting, so the wall lowers the force).
        let (b, w) = (braid(), wall());
        let (_, cr) = w.rest_angle(&b);
        let theta_r = cr.acos();
        for dtheta in [0.05f64, 0.15, 0.25] {
            let t = theta_r + dtheta;
            let (s, c) = t.sin_cos();
            let l = w.loads(&b, s, c);
            let d = b.d90_m() * s;
            let cot2 = (c / s).powi(2);
            let p = 4e5;
            let force = (p - l.pressure_pa) * PI * d * d * (2.0 * cot2 - 1.0) / 4.0 + l.axial_n;
            let h = 1e-6;
            let len = |t: f64| b.fibre_length_m * t.cos();
            let energy = |t: f64| w.rest_length_m * w.energy_per_length(&b, t);
            let gas = |t: f64| {
                let ll = w.loads(&b, t.sin(), t.cos());
                PI * ll.bore_m * ll.bore_m / 4.0 * len(t)
            };
            let dl = len(t + h) - len(t - h);
            let virtual_work =
                (-p * (gas(t + h) - gas(t - h)) + energy(t + h) - energy(t - h)) / dl;
            assert_relative_eq!(force, virtual_work, max_relative = 2e-4);
            // The wall resists contraction: less force than the gas alone gives.
            assert!(force < p * PI * d * d * (2.0 * cot2 - 1.0) / 4.0);
        }
    }

    #[test]
    fn at_zero_pressure_the_stretched_wall_pulls() {
        // The passive force of a pre-stretched muscle (issue 24 #4): at P = 0 the force is the
        // wall's alone, F = −P_w π D² (2 cot² θ − 1)/4 + N_w, and by virtual work it is dW/dL
        // (Klute & Hannaford 2000, the elastic energy the wall stores): positive (a tension)
        // beyond the rest length, where the stretched wall stores energy, negative below it.
        let (b, w) = (braid(), wall());
        let theta_r = w.rest_angle(&b).1.acos();
        let len = |t: f64| b.fibre_length_m * t.cos();
        let energy = |t: f64| w.rest_length_m * w.energy_per_length(&b, t);
        for dtheta in [-0.08f64, -0.04, 0.04, 0.08] {
            let t = theta_r + dtheta;
            let (s, c) = t.sin_cos();
            let l = w.loads(&b, s, c);
            let d = b.d90_m() * s;
            let force =
                -l.pressure_pa * PI * d * d * (2.0 * (c / s).powi(2) - 1.0) / 4.0 + l.axial_n;
            let h = 1e-6;
            let de_dl = (energy(t + h) - energy(t - h)) / (len(t + h) - len(t - h));
            assert_relative_eq!(force, de_dl, max_relative = 2e-4);
            // Shorter angle = longer muscle: stretched beyond the rest length it pulls.
            assert_eq!(force > 0.0, dtheta < 0.0, "dθ {dtheta}: {force} N");
        }
    }

    #[test]
    fn twelve_points_are_converged() {
        let (b, w) = (braid(), wall());
        let t = w.rest_angle(&b).1.acos() + 0.3;
        let fine: Vec<(f64, f64)> = (0..200)
            .map(|k| {
                let x = (k as f64 + 0.5) / 200.0;
                (x, 1.0 / 200.0)
            })
            .collect();
        let (a, f) = (
            w.loads(&b, t.sin(), t.cos()),
            w.loads_with(&b, t.sin(), t.cos(), &fine),
        );
        assert_relative_eq!(a.pressure_pa, f.pressure_pa, max_relative = 1e-5);
        assert_relative_eq!(a.axial_n, f.axial_n, max_relative = 1e-4);
    }

    #[test]
    fn a_wall_outside_its_range_is_named() {
        let b = braid();
        let mut w = wall();
        w.inner_diameter_m = 0.05;
        assert!(
            w.validate(&b)
                .unwrap_err()
                .to_string()
                .contains("wall.inner_diameter_m")
        );
        let mut w = wall();
        w.rest_length_m = 0.5;
        assert!(
            w.validate(&b)
                .unwrap_err()
                .to_string()
                .contains("wall.rest_length_m")
        );
    }
}
