//! A NaN stops the run with the grain named (here one given a NaN velocity).
use crate::common::*;
use grainlab_dem::contact::V3;
use grainlab_dem::system::Wall;

#[test]
fn nan_velocity_stops_the_run_and_names_the_grain() {
    let x = vec![
        V3::new(0.01, 0.005, 0.01),
        V3::new(0.02, 0.005, 0.01),
        V3::new(0.03, 0.005, 0.01),
    ];
    let mut s = system(
        x,
        vec![V3::zeros(); 3],
        R,
        scene(true, vec![Wall::floor()]),
        law(0.5, 0.5),
        1e-5,
    );
    s.advance(10).unwrap();
    s.p.v[1].z = f64::NAN;
    let e = s.advance(10).unwrap_err().to_string();
    assert!(e.contains("particle 1"), "{e}");
}
