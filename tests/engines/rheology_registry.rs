//! Registry-wide tests of the rheologies: every friction law of
//! [`FrictionSpec::examples`] with every regularisation of [`RegularisationSpec::examples`],
//! built from a case file as the engines build them ([`rheology::build`]). A law added to a
//! registry list is tested here with no new test code.
//!
//! What every law must satisfy, whatever its formula:
//! - μ at a vanishing number (I → 0 or J → 0) is its static friction μs, approached
//!   monotonically;
//! - μ and the shear stress η |γ̇| never decrease with the shear rate at fixed pressure;
//! - a bounded regularisation keeps η finite and positive at rest under pressure (and the
//!   unbounded one says so);
//! - where the grains flow fast, every regularisation gives back the friction law, η |γ̇| = μ p;
//! - the well-posed range (Barker et al. 2015, src/rheology/barker2015.rs) is reported, and
//!   the report agrees with the sign of the criterion;
//! - a law that needs a fluid viscosity is refused for a dry case, naming the key.
use grainlab::case::Case;
use grainlab::rheology::barker2015::{self, criterion, ill_posed_ranges, SCAN_HI, SCAN_LO};
use grainlab::rheology::spec::{FrictionSpec, RegularisationSpec};
use grainlab::rheology::{self, Rheology, State};

/// The tiny test collapse (2 mm glass beads, column 2 cm × 4 cm): dry as shipped.
const DRY: &str = include_str!("../../cases/test_collapse_tiny.toml");

/// Solid fraction of the test states.
const PHI: f64 = 0.55;

/// The tiny case in water (η_f = 1e-3 Pa s), so that μ(J) has a fluid viscosity.
fn wet_case() -> Case {
    Case::from_toml(&format!("{DRY}\n[fluid]\nmedium = \"water\"\n")).unwrap()
}

/// Every friction law × every regularisation of the registries, built from the wet case.
fn every_rheology() -> Vec<(String, Rheology)> {
    let base = wet_case();
    let mut out = Vec::new();
    for f in FrictionSpec::examples() {
        for r in RegularisationSpec::examples() {
            let mut case = base.clone();
            case.continuum.friction = f;
            case.continuum.regularisation = r;
            let rh = rheology::build(&case).unwrap();
            out.push((format!("{} + {}", f.model(), r.model()), rh));
        }
    }
    assert_eq!(
        out.len(),
        FrictionSpec::examples().len() * RegularisationSpec::examples().len()
    );
    out
}

/// The state of the rheology's grains at pressure `p` and shear rate `shear`, in water.
fn state(rh: &Rheology, p: f64, shear: f64) -> State {
    let eta_f = wet_case().fluid.properties().unwrap().1;
    rh.grain.state(p, shear, PHI, eta_f)
}

/// Shear rates 0 and 1e-8 … 1e4 1/s, 12 per decade.
fn shear_ladder() -> Vec<f64> {
    std::iter::once(0.0)
        .chain((0..=144).map(|k| 10f64.powf(-8.0 + k as f64 / 12.0)))
        .collect()
}

const PRESSURES: [f64; 3] = [10.0, 1e3, 1e5];

#[test]
fn every_registered_law_validates_and_builds_with_its_defaults() {
    for f in FrictionSpec::examples() {
        f.validate().unwrap();
        rheology::build_friction(&f).unwrap();
    }
    for r in RegularisationSpec::examples() {
        r.validate().unwrap();
    }
    // The default case's choice is the first of each list.
    assert_eq!(FrictionSpec::examples()[0], FrictionSpec::default());
    assert_eq!(
        RegularisationSpec::examples()[0],
        RegularisationSpec::default()
    );
}

#[test]
fn friction_at_a_vanishing_number_is_the_static_friction() {
    for (name, rh) in every_rheology() {
        let law = rh.friction.as_ref();
        let mu_s = law.static_friction();
        assert!(mu_s.is_finite() && mu_s >= 0.0, "{name}: mu_s = {mu_s}");
        assert_eq!(law.mu_at(0.0), mu_s, "{name}");
        // At rest (|γ̇| = 0) the rheology reports μs, whatever the regularisation.
        for p in PRESSURES {
            assert_eq!(rh.evaluate(&state(&rh, p, 0.0)).mu, mu_s, "{name}, p = {p}");
        }
        // μ(X) → μs as X = 10^-1 … 10^-15 → 0, never moving away from it.
        let gaps: Vec<f64> = (1..=15)
            .map(|k| (law.mu_at(10f64.powi(-k)) - mu_s).abs())
            .collect();
        for w in gaps.windows(2) {
            assert!(w[1] <= w[0], "{name}: |mu - mu_s| {gaps:?}");
        }
        if mu_s > 0.0 {
            let last = gaps[gaps.len() - 1];
            assert!(last <= 1e-6 * mu_s, "{name}: |mu(1e-15) - mu_s| = {last:e}");
        }
    }
}

#[test]
fn friction_and_shear_stress_never_decrease_with_the_shear_rate() {
    for (name, rh) in every_rheology() {
        for p in PRESSURES {
            let points: Vec<(f64, f64, f64)> = shear_ladder()
                .into_iter()
                .map(|g| {
                    let r = rh.evaluate(&state(&rh, p, g));
                    (g, r.mu, r.viscosity * g)
                })
                .collect();
            for w in points.windows(2) {
                let ((g0, mu0, tau0), (g1, mu1, tau1)) = (w[0], w[1]);
                assert!(
                    mu1 >= mu0 * (1.0 - 1e-14),
                    "{name}, p = {p}: mu {mu0} at {g0:e} 1/s, {mu1} at {g1:e} 1/s"
                );
                if g0 > 0.0 {
                    assert!(
                        tau1 >= tau0 * (1.0 - 1e-14),
                        "{name}, p = {p}: eta |gamma| {tau0} at {g0:e} 1/s, {tau1} at {g1:e} 1/s"
                    );
                }
            }
        }
    }
}

#[test]
fn viscosity_is_finite_and_positive_at_rest_for_every_bounded_regularisation() {
    for (name, rh) in every_rheology() {
        for p in PRESSURES {
            let rest = rh.viscosity(&state(&rh, p, 0.0));
            if rh.regularisation.bounded() {
                assert!(
                    rest.is_finite() && rest > 0.0,
                    "{name}, p = {p}: eta = {rest}"
                );
                // And continuous there: a creeping state has the same viscosity.
                let creep = rh.viscosity(&state(&rh, p, 1e-12));
                assert!(
                    (creep - rest).abs() <= 1e-6 * rest,
                    "{name}, p = {p}: {creep} vs {rest}"
                );
            } else {
                assert_eq!(rest, f64::INFINITY, "{name}, p = {p}: says it is unbounded");
            }
        }
    }
}

/// Without pressure there is no strength, but never a NaN: every law and regularisation
/// gives a finite η ≥ 0 at every shear rate (the unbounded one: while shearing).
#[test]
fn viscosity_without_pressure_is_finite() {
    for (name, rh) in every_rheology() {
        for g in shear_ladder() {
            let r = rh.evaluate(&state(&rh, 0.0, g));
            assert!(!r.mu.is_nan(), "{name}, {g:e} 1/s: mu = {}", r.mu);
            if rh.regularisation.bounded() || g > 0.0 {
                let eta = r.viscosity;
                assert!(
                    eta.is_finite() && eta >= 0.0,
                    "{name}, {g:e} 1/s: eta = {eta}"
                );
            }
        }
    }
}

#[test]
fn every_regularisation_gives_back_the_friction_law_in_fast_flow() {
    let (p, shear) = (1e3, 1e3);
    for (name, rh) in every_rheology() {
        let s = state(&rh, p, shear);
        let r = rh.evaluate(&s);
        let tau = r.viscosity * shear;
        let law = r.mu * p;
        assert!(
            (tau - law).abs() <= 1e-6 * law,
            "{name}: eta |gamma| = {tau} Pa, mu p = {law} Pa"
        );
    }
}

#[test]
fn the_well_posed_range_is_reported_for_every_law() {
    for f in FrictionSpec::examples() {
        let law = rheology::build_friction(&f).unwrap();
        let law = law.as_ref();
        let line = barker2015::report(law);
        eprintln!("{}: {line}", f.model());
        assert!(
            line.contains(&format!(" {} in ", law.number().symbol())),
            "{line}"
        );
        let ranges = ill_posed_ranges(law, SCAN_LO, SCAN_HI);
        assert_eq!(line.contains("ill posed"), !ranges.is_empty(), "{line}");
        // Sorted, disjoint, inside the scan; the criterion is ≥ 0 inside each interval and
        // < 0 in each gap between them (and before the first, after the last).
        let mut edges = vec![SCAN_LO];
        for &(a, b) in &ranges {
            assert!(a >= SCAN_LO && b <= SCAN_HI && a < b, "{ranges:?}");
            assert!(a >= *edges.last().unwrap(), "{ranges:?}");
            let mid = (a * b).sqrt();
            assert!(criterion(law, mid) >= 0.0, "{}: C({mid:e})", f.model());
            edges.push(a);
            edges.push(b);
        }
        edges.push(SCAN_HI);
        for gap in edges.chunks(2) {
            let (a, b) = (gap[0], gap[1]);
            if b > a * (1.0 + 1e-6) {
                let mid = (a * b).sqrt();
                assert!(criterion(law, mid) < 0.0, "{}: C({mid:e})", f.model());
            }
        }
    }
}

#[test]
fn a_law_that_needs_a_fluid_viscosity_is_refused_for_a_dry_case() {
    for f in FrictionSpec::examples() {
        let text = format!(
            "{DRY}\n[continuum]\nfriction = {{ model = \"{}\" }}\n",
            f.model()
        );
        let needs = rheology::build_friction(&f)
            .unwrap()
            .needs_fluid_viscosity();
        match (needs, Case::from_toml(&text)) {
            (true, Err(e)) => {
                let e = e.to_string();
                assert!(e.contains("continuum.friction.model"), "{e}");
                assert!(e.contains("fluid"), "{e}");
            }
            (false, Ok(_)) => {}
            (needs, r) => panic!("{}: needs a fluid = {needs}, parse {r:?}", f.model()),
        }
    }
}
