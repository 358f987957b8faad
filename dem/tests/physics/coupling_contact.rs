//! A grain resting on the floor in a viscous fluid feels no drag. This pins step 3 of the
//! coupler, the net contact force estimated from the change of velocity: without it the
//! Patankar prediction u* would let the grain fall through the floor and hand it a drag
//! β W'/(m/Δt + β) ≈ 0.78 W' upwards at Δt β/m = 3.6 (W' its buoyant weight), so that it
//! would hover on a cushion of spurious drag. With it, rⁿ = W' − Fⁿ⁻¹_drag and the drag decays
//! by R/(1 + R) per interval, R = Δt β/m, to zero.
use crate::coupling_common::*;
use grainlab::closures::{self, DragSpec, SchemeSpec};
use grainlab_dem::contact::V3;
use grainlab_dem::coupling::UniformFluid;
use grainlab_dem::system::Wall;

#[test]
fn a_grain_at_rest_on_the_floor_feels_no_drag() {
    // 1 mm glass in a 0.1 Pa s liquid: β/m ≈ 720 /s. DEM step 1e-5 s (0.16 T_R).
    let (d, rho_s, fluid): (f64, f64, (f64, f64)) = (1e-3, 2500.0, (1000.0, 0.1));
    let dt = 1e-5;
    let vol = std::f64::consts::PI * d.powi(3) / 6.0;
    let w_buoyant = (rho_s - fluid.0) * vol * G;
    for spec in DragSpec::registry() {
        let name = closures::build(&spec).name();
        for (scheme, steps) in [
            (SchemeSpec::Patankar, 500),
            (SchemeSpec::Patankar, 50),
            (SchemeSpec::Explicit, 50),
        ] {
            let mut dem = grains(
                vec![V3::new(0.0, 0.005, 0.5 * d)],
                d,
                rho_s,
                vec![Wall::floor()],
                dt,
            );
            let mut c = coupler(&spec, scheme, fluid, false);
            let water = UniformFluid::at_rest(fluid.0, gravity(), 1.0);
            let intervals = 50_000 / steps;
            run(&mut dem, &mut c, &water, steps as u64, intervals as usize).unwrap();
            let ratio = c.max_stiffness();
            let f = c.forces()[0];
            let speed = dem.p.v[0].norm();
            println!(
                "{name} {} Δt β/m = {ratio:.2}: |drag| / W' = {:.1e}, |v| = {speed:.1e} m/s",
                scheme.name(),
                f.drag.norm() / w_buoyant
            );
            assert!(
                f.drag.norm() < 1e-3 * w_buoyant,
                "{name} {}: drag {}",
                scheme.name(),
                f.drag
            );
            assert!(speed < 1e-6, "{name} {}: |v| = {speed}", scheme.name());
            // And the buoyancy is there: the floor carries W', not the full weight.
            assert!((f.pressure.z - fluid.0 * vol * G).abs() < 1e-12 * w_buoyant);
        }
    }
}
