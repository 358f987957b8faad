//! Loose and dense packings by construction: the tiny test column (L0 = 10 d, H0 = 20 d,
//! slab 3 d) in water, settled under its buoyant weight with the grains' friction in the
//! first stage (`compaction = "frictional"`, loose) and without (`compaction =
//! "frictionless"`, dense); their interior solid fractions (away from the walls and the top)
//! must differ by at least 0.04.
use grainlab::case::Case;
use grainlab_dem::contact::{ContactLaw, NormalModel, RollingModel, TangentialModel};
use grainlab_dem::prepare::PrepareInfo;
use grainlab_dem::run::{packing_for, RunOptions};
use grainlab_dem::{with_law, WithLaw};

struct Prepare<'a>(&'a Case);

impl WithLaw for Prepare<'_> {
    type Output = PrepareInfo;
    fn apply<N: NormalModel, T: TangentialModel, R: RollingModel>(
        self,
        law: ContactLaw<N, T, R>,
    ) -> PrepareInfo {
        let (_, info, _) = packing_for(self.0, law, &RunOptions::default()).unwrap();
        info.unwrap()
    }
}

/// The tiny column in water prepared with `compaction`, its `column.packing` set to `phi`.
fn prepared(compaction: &str, phi: f64) -> PrepareInfo {
    let text = include_str!("../../../cases/test_collapse_tiny.toml")
        .replace("[column]", "[fluid]\nmedium = \"water\"\n\n[column]")
        .replace("packing = 0.6", &format!("packing = {phi}"))
        .replace(
            "prepare = { settle_time = 0.6, rest_threshold = 1e-4 }",
            &format!(
                "prepare = {{ settle_time = 0.6, rest_threshold = 1e-4, compaction = \"{compaction}\" }}"
            ),
        );
    let case = Case::from_toml(&text).unwrap();
    assert!(case.dem.prepare.compaction.is_some());
    with_law(&case, Prepare(&case))
}

#[test]
fn loose_and_dense_packings_differ_by_construction() {
    let loose = prepared("frictional", 0.57);
    let dense = prepared("frictionless", 0.63);
    for (name, p) in [
        ("loose (frictional)", &loose),
        ("dense (frictionless)", &dense),
    ] {
        println!(
            "{name}: {} grains, bulk phi {:.4}, interior phi {:.4}, settled {:.3} s",
            p.kept, p.packing, p.interior, p.settle_time
        );
    }
    assert!(
        dense.interior - loose.interior >= 0.04,
        "interior phi: loose {:.4}, dense {:.4}",
        loose.interior,
        dense.interior
    );
}

/// A packing settled under the buoyant weight carries the fluid density in its key: it is
/// refused for the dry case and for another liquid; settled dry (`load = "dry"`), it is the
/// dry case's.
#[test]
fn the_packing_key_holds_the_preparation_load() {
    use grainlab_dem::prepare::case_key;
    let tiny = include_str!("../../../cases/test_collapse_tiny.toml");
    let wet = |fluid: &str, load: &str| {
        let text = tiny
            .replace("[column]", &format!("[fluid]\n{fluid}\n\n[column]"))
            .replace(
                "prepare = { settle_time = 0.6, rest_threshold = 1e-4 }",
                &format!("prepare = {{ settle_time = 0.6, rest_threshold = 1e-4{load} }}"),
            );
        case_key(&Case::from_toml(&text).unwrap())
    };
    let dry = case_key(&Case::from_toml(tiny).unwrap());
    let water = wet("medium = \"water\"", "");
    let liquid = wet(
        "medium = \"custom\"\ndensity = 1010.0\nviscosity = 0.74",
        "",
    );
    assert_ne!(water, dry);
    assert_ne!(water, liquid);
    assert_eq!(wet("medium = \"water\"", ", load = \"buoyant\""), water);
    assert_eq!(wet("medium = \"water\"", ", load = \"dry\""), dry);
}
