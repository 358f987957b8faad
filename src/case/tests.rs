use super::*;

const SMALL: &str = include_str!("../../cases/collapse_dry_small.toml");
const FULL: &str = include_str!("../../cases/collapse_dry.toml");

fn err(text: &str) -> String {
    Case::from_toml(text).unwrap_err().to_string()
}

#[test]
fn shipped_cases_are_valid() {
    let small = Case::from_toml(SMALL).unwrap();
    let full = Case::from_toml(FULL).unwrap();
    assert!((full.column.aspect_ratio() - 2.0).abs() < 1e-12);
    assert!((small.column.aspect_ratio() - 2.0).abs() < 1e-12);
    // The estimate: about 17,000 grains in the full case.
    let n = full.expected_grains();
    assert!((15_000..20_000).contains(&n), "{n}");
}

#[test]
fn unknown_key_is_named() {
    let text = SMALL.replace("restitution = 0.5", "restitution = 0.5\nrestitutoin = 0.4");
    let e = err(&text);
    assert!(e.contains("restitutoin"), "{e}");
}

#[test]
fn unknown_key_in_a_model_table_is_named() {
    let text = SMALL.replace("spread = 0.1", "spread = 0.1, sigma = 2");
    let e = err(&text);
    assert!(e.contains("sigma"), "{e}");
}

#[test]
fn unknown_model_is_named() {
    let text = SMALL.replace("model = \"hertz\"", "model = \"hetz\"");
    let e = err(&text);
    assert!(e.contains("hetz"), "{e}");
}

#[test]
fn negative_size_is_refused_with_its_key() {
    let text = SMALL.replace("diameter = 2e-3", "diameter = -2e-3");
    let e = err(&text);
    assert!(
        e.contains("grains.size.diameter") && e.contains("positive"),
        "{e}"
    );
}

#[test]
fn restitution_above_one_is_refused() {
    let e = err(&SMALL.replace("restitution = 0.5", "restitution = 1.2"));
    assert!(e.contains("grains.restitution"), "{e}");
}

#[test]
fn dt_past_the_bound_is_refused_with_the_bound_printed() {
    let e = err(&SMALL.replace("dt = 2e-5", "dt = 1e-4"));
    assert!(e.contains("dem.dt") && e.contains("stability bound"), "{e}");
    // The bound is 0.2 T_R of the smallest grain, printed.
    let case = Case::from_toml(SMALL).unwrap();
    let bound = MAX_RAYLEIGH_FRACTION * case.grains.rayleigh_time();
    assert!(e.contains(&format!("{bound:.3e}")), "{e}");
}

#[test]
fn column_outside_the_domain_is_refused() {
    let e = err(&SMALL.replace("length = 0.04 ", "length = 0.5 "));
    assert!(e.contains("column.length") && e.contains("outside"), "{e}");
}

#[test]
fn packing_above_random_close_packing_is_refused() {
    let e = err(&SMALL.replace("packing = 0.6", "packing = 0.7"));
    assert!(e.contains("column.packing"), "{e}");
}

#[test]
fn custom_fluid_needs_its_properties() {
    let e = err(&SMALL.replace("medium = \"none\"", "medium = \"custom\"\ndensity = 1000.0"));
    assert!(e.contains("fluid.viscosity"), "{e}");
    let ok = Case::from_toml(&SMALL.replace(
        "medium = \"none\"",
        "medium = \"custom\"\ndensity = 1010.0\nviscosity = 0.012",
    ))
    .unwrap();
    assert_eq!(ok.fluid.properties(), Some((1010.0, 0.012)));
}

#[test]
fn wrong_type_is_named() {
    let e = err(&SMALL.replace("seed = 1", "seed = \"one\""));
    assert!(e.contains("seed"), "{e}");
}

#[test]
fn narrow_slab_is_refused() {
    let e = err(&SMALL.replace("width = 0.008 ", "width = 0.003 "));
    assert!(e.contains("domain.width"), "{e}");
}

#[test]
fn cell_kernel_with_a_width_is_refused_by_key() {
    let text = SMALL.replace(
        "kernel = { model = \"gaussian\", width = 2e-3 }",
        "kernel = { model = \"cell\", width = 1e-3 }",
    );
    assert!(text.contains("model = \"cell\""));
    let e = err(&text);
    assert!(e.contains("width"), "{e}");
}

/// SMALL with these lines added to its `[dem]` table.
fn with_dem(lines: &str) -> String {
    SMALL.replace("[dem]\n", &format!("[dem]\n{lines}\n"))
}

/// SMALL with grain–grain and grain–wall sliding friction set to zero.
fn frictionless(text: &str) -> String {
    text.replace("friction = 0.5 ", "friction = 0.0 ")
}

#[test]
fn contact_sub_models_default_to_history_and_epsd2_when_mu_r_is_positive() {
    let case = Case::from_toml(SMALL).unwrap();
    assert!(case.grains.rolling_friction > 0.0);
    assert_eq!(case.dem.tangential_model(), TangentialSpec::History {});
    assert_eq!(case.dem.rolling_model(&case.grains), RollingSpec::Epsd2 {});
    let flat = Case::from_toml(&SMALL.replace("rolling_friction = 0.1", "rolling_friction = 0.0"))
        .unwrap();
    assert_eq!(flat.dem.rolling_model(&flat.grains), RollingSpec::None {});
}

#[test]
fn contact_sub_models_are_read_from_their_tables() {
    let text = frictionless(&with_dem(
        "tangential = { model = \"none\" }\nrolling = { model = \"epsd2\" }",
    ));
    let case = Case::from_toml(&text).unwrap();
    assert_eq!(case.dem.tangential_model(), TangentialSpec::None {});
    assert_eq!(case.dem.rolling_model(&case.grains), RollingSpec::Epsd2 {});
}

#[test]
fn packing_fingerprint_text_is_unchanged_without_the_sub_model_keys() {
    // cfddem hashes this text: cases without the new keys keep their packings.
    let case = Case::from_toml(SMALL).unwrap();
    let text = format!("{:?}", case.dem);
    assert!(
        text.starts_with("Dem { dt: Some(2e-5), rayleigh_fraction: None, skin: None, normal: Hertz, prepare: Prepare {"),
        "{text}"
    );
    let given = Case::from_toml(&with_dem("tangential = { model = \"history\" }")).unwrap();
    assert!(format!("{:?}", given.dem).contains("tangential: History"));
}

#[test]
fn rolling_none_with_a_rolling_coefficient_is_refused_by_key() {
    let e = err(&with_dem("rolling = { model = \"none\" }"));
    assert!(
        e.contains("dem.rolling.model") && e.contains("grains.rolling_friction"),
        "{e}"
    );
}

#[test]
fn epsd2_without_a_rolling_coefficient_is_refused_by_key() {
    let text = with_dem("rolling = { model = \"epsd2\" }")
        .replace("rolling_friction = 0.1", "rolling_friction = 0.0");
    let e = err(&text);
    assert!(
        e.contains("dem.rolling.model") && e.contains("grains.rolling_friction > 0"),
        "{e}"
    );
}

#[test]
fn no_tangential_force_with_friction_is_refused_by_key() {
    let e = err(&with_dem("tangential = { model = \"none\" }"));
    assert!(
        e.contains("dem.tangential.model") && e.contains("grains.friction"),
        "{e}"
    );
    // Grain–grain friction off but the walls still frictional.
    let text = with_dem("tangential = { model = \"none\" }")
        .replace("friction = 0.5            # grain–grain", "friction = 0.0");
    let e = err(&text);
    assert!(
        e.contains("dem.tangential.model") && e.contains("grains.wall_friction"),
        "{e}"
    );
}

#[test]
fn unknown_key_or_model_in_a_sub_model_table_is_named() {
    let e = err(&with_dem("tangential = { model = \"history\", mu = 0.3 }"));
    assert!(e.contains("mu"), "{e}");
    let e = err(&with_dem("rolling = { model = \"epsd3\" }"));
    assert!(e.contains("epsd3"), "{e}");
    let e = err(&SMALL.replace(
        "normal = { model = \"hertz\" }",
        "normal = { model = \"hertz\", stiffness = 1.0 }",
    ));
    assert!(e.contains("stiffness"), "{e}");
}

/// SMALL in water.
fn in_water(text: &str) -> String {
    text.replace("medium = \"none\"", "medium = \"water\"")
}

#[test]
fn preparation_load_defaults_to_buoyant_with_a_fluid_and_dry_without() {
    let dry = Case::from_toml(SMALL).unwrap();
    assert_eq!(dry.prepare_load(), PrepareLoad::Dry);
    assert_eq!(dry.prepare_gravity_factor(), 1.0);
    let wet = Case::from_toml(&in_water(SMALL)).unwrap();
    assert_eq!(wet.prepare_load(), PrepareLoad::Buoyant);
    assert!((wet.prepare_gravity_factor() - 0.6).abs() < 1e-12);
    let given = Case::from_toml(&in_water(&with_dem(
        "prepare = { settle_time = 1.0, rest_threshold = 1e-6, load = \"dry\" }",
    )))
    .unwrap();
    assert_eq!(given.prepare_load(), PrepareLoad::Dry);
    assert_eq!(given.prepare_gravity_factor(), 1.0);
}

#[test]
fn preparation_keys_are_read_and_printed_only_when_given() {
    let case = Case::from_toml(&with_dem(
        "prepare = { settle_time = 1.0, rest_threshold = 1e-6, compaction = \"frictional\" }",
    ))
    .unwrap();
    assert_eq!(case.dem.prepare.compaction, Some(Compaction::Frictional));
    assert!(format!("{:?}", case.dem).contains("compaction: Frictional"));
    let plain = Case::from_toml(SMALL).unwrap();
    let text = format!("{:?}", plain.dem.prepare);
    assert!(
        !text.contains("load") && !text.contains("compaction"),
        "{text}"
    );
}

#[test]
fn unknown_preparation_key_or_value_is_named() {
    let e = err(&with_dem(
        "prepare = { settle_time = 1.0, rest_threshold = 1e-6, lod = \"dry\" }",
    ));
    assert!(e.contains("lod"), "{e}");
    let e = err(&in_water(&with_dem(
        "prepare = { settle_time = 1.0, rest_threshold = 1e-6, load = \"wet\" }",
    )));
    assert!(e.contains("wet") && e.contains("load"), "{e}");
    let e = err(&with_dem(
        "prepare = { settle_time = 1.0, rest_threshold = 1e-6, compaction = \"tight\" }",
    ));
    assert!(e.contains("tight") && e.contains("compaction"), "{e}");
}

#[test]
fn buoyant_preparation_without_a_fluid_or_with_floating_grains_is_refused_by_key() {
    let e = err(&with_dem(
        "prepare = { settle_time = 1.0, rest_threshold = 1e-6, load = \"buoyant\" }",
    ));
    assert!(e.contains("dem.prepare.load") && e.contains("fluid"), "{e}");
    let heavy = SMALL.replace(
        "medium = \"none\"",
        "medium = \"custom\"\ndensity = 3000.0\nviscosity = 0.01",
    );
    let e = err(&heavy);
    assert!(e.contains("dem.prepare.load") && e.contains("dry"), "{e}");
    Case::from_toml(&with_dem_in(
        &heavy,
        "prepare = { settle_time = 1.0, rest_threshold = 1e-6, load = \"dry\" }",
    ))
    .unwrap();
}

/// `text` with these lines added to its `[dem]` table.
fn with_dem_in(text: &str, lines: &str) -> String {
    text.replace("[dem]\n", &format!("[dem]\n{lines}\n"))
}

#[test]
fn dt_past_the_bound_runs_only_with_the_bounds_overridden_and_is_recorded() {
    let past = SMALL.replace("dt = 2e-5", "dt = 1e-4");
    let enforced = Case::from_toml_with(&past, Bounds::Enforce).unwrap_err();
    assert!(enforced.to_string().contains("dem.dt"), "{enforced}");
    let case = Case::from_toml_with(&past, Bounds::Override).unwrap();
    assert_eq!(case.dem.time_step(&case.grains), 1e-4);
    let b = case.exceeded_bounds();
    assert_eq!(b.len(), 1, "{b:?}");
    assert_eq!(b[0].key, "dem.dt");
    let bound = MAX_RAYLEIGH_FRACTION * case.grains.rayleigh_time();
    assert!(b[0].message.contains(&format!("{bound:.3e}")), "{b:?}");
    let (name, value) = case.overridden_bounds_attr().unwrap();
    assert_eq!(name, OVERRIDDEN_BOUNDS_ATTR);
    assert!(value.starts_with("dem.dt = 1.000e-4 s exceeds"), "{value}");
    // Inside the bounds, the override changes nothing and records nothing.
    let inside = Case::from_toml_with(SMALL, Bounds::Override).unwrap();
    assert!(inside.exceeded_bounds().is_empty());
    assert_eq!(inside.overridden_bounds_attr(), None);
}

#[test]
fn rayleigh_fraction_past_the_bound_needs_the_override_and_a_bad_dt_is_refused_anyway() {
    let past = SMALL.replace("dt = 2e-5", "rayleigh_fraction = 0.6");
    let e = err(&past);
    assert!(e.contains("dem.rayleigh_fraction"), "{e}");
    let case = Case::from_toml_with(&past, Bounds::Override).unwrap();
    let dt = case.dem.time_step(&case.grains) / case.grains.rayleigh_time();
    assert!((dt - 0.6).abs() < 1e-12, "{dt}");
    assert_eq!(case.exceeded_bounds()[0].key, "dem.rayleigh_fraction");
    // The override is for stability bounds only: a meaningless step is still refused.
    for bad in ["dt = -1e-5", "dt = 0.0", "rayleigh_fraction = 0.0"] {
        let text = SMALL.replace("dt = 2e-5", bad);
        let e = Case::from_toml_with(&text, Bounds::Override).unwrap_err();
        assert!(
            e.to_string().contains(bad.split(' ').next().unwrap()),
            "{e}"
        );
    }
}

#[test]
fn hooke_bound_is_overridable_too() {
    // k_n = 1e5 N/m: contact time 1.9e-5 s for the 1.8 mm grains, its twentieth below dt.
    let text = SMALL.replace(
        "normal = { model = \"hertz\" }",
        "normal = { model = \"hooke\", stiffness = 1e5 }",
    );
    assert_ne!(text, SMALL);
    let e = err(&text);
    assert!(e.contains("Hooke stability bound"), "{e}");
    let case = Case::from_toml_with(&text, Bounds::Override).unwrap();
    let b = case.exceeded_bounds();
    assert!(b.iter().any(|b| b.message.contains("Hooke")), "{b:?}");
}

#[test]
fn grain_reordering_is_off_unless_given_and_leaves_the_packing_fingerprint() {
    assert_eq!(Case::from_toml(SMALL).unwrap().grain_sort_every(), 0);
    let given = Case::from_toml(&with_dem("sort_every = 250")).unwrap();
    assert_eq!(given.grain_sort_every(), 250);
    // Off is accepted everywhere; the key leaves the packing's fingerprint as it was.
    let off = Case::from_toml(&in_water(&with_dem("sort_every = 0"))).unwrap();
    assert_eq!(off.grain_sort_every(), 0);
    assert_eq!(
        format!("{:?}", given.dem),
        format!("{:?}", Case::from_toml(SMALL).unwrap().dem)
    );
}

#[test]
fn grain_reordering_of_a_coupled_or_nscd_run_is_refused_by_key() {
    for text in [
        in_water(&with_dem("sort_every = 1000")),
        with_dem("sort_every = 1000\nmethod = \"nscd\""),
    ] {
        let e = err(&text);
        assert!(
            e.contains("dem.sort_every") && e.contains("per grain"),
            "{e}"
        );
    }
    let e = err(&with_dem("sort_every = -1"));
    assert!(e.contains("sort_every"), "{e}");
}
