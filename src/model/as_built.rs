//! The as-built fibre length: a build's turns from its measured deflated length.
//!
//! The nominal rule takes a build's fibre length from its prototype code: L_y = π n D_o / sin θ_o
//! (4-1, 4-2 at θ_o = 20°). A real build is a piece of braid cut and clamped by hand, and the
//! concentric table's own deflated lengths say it is not exactly that long: under 2.3 kg the
//! D1.9_E1.3_B2 prototypes hang at L₀/L_y = 0.946, 0.920 and 0.926 for n = 1, 2, 3 (Table A-1).
//!
//! Builds of one braid (D_o), fixture (d) and bladder (B) under one hanging mass are one state
//! when deflated: the mass pulls each braid narrow onto the same bladder, so every model of the
//! state puts them at one c₀ = L₀ / L_y (4-2: L = L_y cos θ). Their deflated lengths therefore
//! measure their fibre lengths: with c̄₀ the mean of L₀ / L_y,nominal over the builds of the
//! group, build i's fibre length is L₀,i / c̄₀, that is n_i · (L₀,i / L_y,i) / c̄₀ turns of the
//! same sleeve (D_90 = D_o / sin θ_o belongs to the weave, not to the cut length). A group of
//! one build keeps its nominal turns: a single deflated length cannot tell a longer cut from a
//! different state.
//!
//! Why not the bladder's diameter for c₀ (D₀ = B + t_f, the braid resting round on its
//! bladder)? That reading gives c₀ = 0.929 for the D1.9 braid on B2.0, close to these groups'
//! means, but puts the D0.9 braid on the same 2.0 cm bladder at 51° (c₀ = 0.63) where its
//! builds hang at c₀ = 0.86–0.87: a bladder wider than the braid is folded at deflation (thesis
//! 3.3.5), and what holds the braid then is not known. The group mean needs no such assumption.
//!
//! Only the deflated lengths (inputs of a concentric test) enter, never the measured contraction.

/// The turns of a build whose deflated ratio L₀ / L_y,nominal is `ratio`, in a group of builds
/// whose mean ratio is `group_ratio`, from its nominal turns `nominal_turns`.
pub fn as_built_turns(nominal_turns: f64, ratio: f64, group_ratio: f64) -> f64 {
    nominal_turns * ratio / group_ratio
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::muscle::fibre_length;
    use approx::assert_relative_eq;

    /// n1_D1.9_E1.3 under 2.3 kg (Table A-1): L₀ = 16.5 cm against L_y = π · 1.9 / sin 20° =
    /// 17.4523 cm, ratio 0.94544; n2 32.1 / 34.9045 = 0.91965, n3 48.5 / 52.3568 = 0.92634; mean
    /// 0.93047. n1 as built: 0.94544 / 0.93047 = 1.01608 turns, L_y = 17.733 cm.
    #[test]
    fn the_one_turn_build_is_longer_than_its_code() {
        let ly = |n: f64| fibre_length(n, 1.9);
        let ratios = [16.5 / ly(1.0), 32.1 / ly(2.0), 48.5 / ly(3.0)];
        let mean = ratios.iter().sum::<f64>() / 3.0;
        assert_relative_eq!(mean, 0.93047, epsilon = 1e-5);
        let n1 = as_built_turns(1.0, ratios[0], mean);
        assert_relative_eq!(n1, 1.01608, epsilon = 1e-5);
        assert_relative_eq!(fibre_length(n1, 1.9), 17.733, epsilon = 1e-3);
        // Every build of the group, as built, hangs at the group's state.
        for (i, r) in ratios.iter().enumerate() {
            let n = (i + 1) as f64;
            let l0 = r * ly(n);
            let built = fibre_length(as_built_turns(n, *r, mean), 1.9);
            assert_relative_eq!(l0 / built, mean, epsilon = 1e-12);
        }
    }
}
