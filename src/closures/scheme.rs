//! The registry of time-coupling schemes (`[coupling] scheme = "..."`).
//!
//! The schemes themselves advance grains, so they live with the DEM
//! (`grainlab_dem::coupling`); this is only the case file's choice, kept beside the drag
//! laws' registry [`super::DragSpec`] so that both engines can name it.
use serde::Deserialize;

/// How the drag enters the grains' time step.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum SchemeSpec {
    /// The seed lecture's semi-implicit Patankar scheme: the grain velocity is predicted with
    /// the drag implicit, and the drag force is estimated from that prediction; the force is
    /// held over the coupling interval.
    Patankar,
    /// The drag from the current grain velocity (unstable once Δt β / m exceeds 2).
    Explicit,
    /// Patankar at every DEM step: the drag implicit in each kick of each DEM step, the
    /// other fluid forces held over the interval (the viscous regime, β Δt_DEM/m ≳ 1).
    /// The default.
    #[default]
    #[serde(rename = "patankar_step")]
    PatankarStep,
}

impl SchemeSpec {
    /// Every scheme, for the tests that run over all of them.
    pub fn registry() -> Vec<SchemeSpec> {
        let all = vec![
            SchemeSpec::Patankar,
            SchemeSpec::Explicit,
            SchemeSpec::PatankarStep,
        ];
        // A new variant makes this match non-exhaustive: add it to `all` above as well.
        for s in &all {
            match s {
                SchemeSpec::Patankar | SchemeSpec::Explicit | SchemeSpec::PatankarStep => {}
            }
        }
        all
    }

    /// Name as written in the case file.
    pub fn name(&self) -> &'static str {
        match self {
            SchemeSpec::Patankar => "patankar",
            SchemeSpec::Explicit => "explicit",
            SchemeSpec::PatankarStep => "patankar_step",
        }
    }
}

/// How the fluid's pressure answers the grains' change of fluid fraction
/// (`[coupling] projection = "..."`; docs/cfddem.md, "Where Patankar fails").
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum ProjectionSpec {
    /// Mixture continuity: the pressure increment is shared by the fluid and the grains'
    /// expected answer to it (their pressure mobility through the drag), so the
    /// porosity–pressure loop is implicit and the coupling interval is set by accuracy.
    #[default]
    Mixture,
    /// The fluid alone answers the grains' last change of ε; the grains feel the pressure an
    /// interval later (stable only below the porosity–pressure bound).
    Fluid,
}

impl ProjectionSpec {
    /// Every projection, for the tests that run over all of them.
    pub fn registry() -> Vec<ProjectionSpec> {
        let all = vec![ProjectionSpec::Mixture, ProjectionSpec::Fluid];
        // A new variant makes this match non-exhaustive: add it to `all` above as well.
        for s in &all {
            match s {
                ProjectionSpec::Mixture | ProjectionSpec::Fluid => {}
            }
        }
        all
    }

    /// Name as written in the case file.
    pub fn name(&self) -> &'static str {
        match self {
            ProjectionSpec::Mixture => "mixture",
            ProjectionSpec::Fluid => "fluid",
        }
    }
}
