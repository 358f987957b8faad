//! A fluid-filled box with a packed bed at rest stays at rest: the grains feel their
//! buoyancy and the pressure stays hydrostatic.
//!
//! The tiny test column is settled under its buoyant weight (the default preparation of an
//! immersed case, gravity g (1 − ρ_f/ρ_s)), its gate kept closed, then immersed in water at
//! hydrostatic rest and coupled for 0.1 s (Patankar, Di Felice). Its contacts carry at t = 0
//! the load the fluid leaves them, so nothing should move more than the dry column (settled
//! and run dry) creeps.
//!
//! The exchange kernel is the Gaussian of width 2 d (semi-resolved). With the cell kernel the
//! same test failed (measured with the dry preparation of before): its fastest grain moves at 4.2e-3 m/s, 4× the dry bed's creep (3.5e-2 m/s
//! before the fluid took the drag's reaction implicitly; docs/cfddem.md, "Known
//! limitations").
use grainlab::case::Case;
use grainlab_dem::cfd::Immersed;
use grainlab_dem::contact::{ContactLaw, NormalModel, RollingModel, TangentialModel};
use grainlab_dem::run::{packing_for, RunOptions};
use grainlab_dem::{with_law, WithLaw};

struct Job<'a>(&'a Case, bool);

impl WithLaw for Job<'_> {
    type Output = (f64, f64, f64, f64, f64);
    fn apply<N: NormalModel, T: TangentialModel, R: RollingModel>(
        self,
        law: ContactLaw<N, T, R>,
    ) -> Self::Output {
        let case = self.0;
        let (mut sys, _, _) = packing_for(case, law, &RunOptions::default()).unwrap();
        if !self.1 {
            sys.advance((0.1 / sys.dt).round() as u64).unwrap();
            let vdry = sys.p.v.iter().map(|v| v.norm()).fold(0.0, f64::max);
            return (vdry, 0.0, 0.0, 0.0, 0.0);
        }
        let every = 500;
        let mut c = Immersed::from_case(case, &sys.p, sys.dt, every).unwrap();
        let total = (0.1 / sys.dt).round() as u64;
        let mut done = 0;
        while done < total {
            c.interval(&mut sys, c.steps).unwrap();
            done += c.steps;
        }
        let vmax = sys.p.v.iter().map(|v| v.norm()).fold(0.0, f64::max);
        let (a, b) = c.fluid.fluid.vel.max_speeds();
        let excess = c
            .fluid
            .fluid
            .p
            .iter()
            .zip(&c.fluid.p_hydrostatic)
            .map(|(p, h)| (p - h).abs())
            .fold(0.0, f64::max);
        // Buoyancy: the pressure force on every grain against ρ_f V g.
        let f = c.coupler.forces();
        let buoy = (0..sys.p.len())
            .map(|i| {
                let want = 1000.0 * sys.p.volume(i) * grainlab::GRAVITY;
                (f[i].pressure.z - want).abs() / want
            })
            .fold(0.0, f64::max);
        let drag = (0..sys.p.len())
            .map(|i| f[i].drag.norm() / (sys.p.m[i] * grainlab::GRAVITY))
            .fold(0.0, f64::max);
        (vmax, a.max(b), excess, buoy, drag)
    }
}

/// The tiny column in water with the exchange kernel `kernel` (a TOML inline table) stays at
/// rest.
fn bed_at_rest(kernel: &str) {
    let text = include_str!("../../../cases/test_collapse_tiny.toml")
        .replace("[column]", "[fluid]\nmedium = \"water\"\n\n[column]")
        + &format!("\n[coupling]\nkernel = {kernel}\n");
    let case = Case::from_toml(&text).unwrap();
    let (vmax, umax, excess, buoy, drag) = with_law(&case, Job(&case, true));
    let dry = Case::from_toml(include_str!("../../../cases/test_collapse_tiny.toml")).unwrap();
    let vdry = with_law(&dry, Job(&dry, false)).0;
    println!("dry bed, dry packing, same 0.1 s: max grain speed {vdry:.3e} m/s");
    println!("max grain speed {vmax:.3e} m/s, max fluid speed {umax:.3e} m/s, max |p - p_h| {excess:.3e} Pa, buoyancy error {buoy:.3e}, max drag/weight {drag:.3e}");
    // The dry packing is not perfectly at rest either (it creeps at vdry after the
    // preparation); immersed, the buoyant packing's grains must move no more than that (the
    // fluid at rest only adds buoyancy and damping) and the fluid only as fast as the grains
    // displace it.
    assert!(vmax <= vdry, "grains move: {vmax} m/s, dry {vdry} m/s");
    assert!(
        umax <= vdry,
        "fluid moves: {umax} m/s, dry grains {vdry} m/s"
    );
    let d = 2e-3;
    // ρ_f g d = 19.6 Pa: the excess pressure stays far below one grain's hydrostatic head.
    assert!(
        excess < 1e-2 * 1000.0 * grainlab::GRAVITY * d,
        "{excess} Pa"
    );
    assert!(buoy < 1e-2, "buoyancy off by {buoy}");
    assert!(drag < 1e-2, "drag/weight {drag}");
}

#[test]
fn an_immersed_bed_at_rest_stays_at_rest() {
    bed_at_rest("{ model = \"gaussian\", width = 4e-3 }");
}
