//! The two-fluid continuum: grains and interstitial fluid as two phases with their own
//! velocities, the grains' solid fraction φ evolving by dilatancy, and the excess pore
//! pressure that couples them (docs/two-fluid.md has the derivation and the papers).
//!
//! # Equations
//!
//! Per unit volume, φ the solid fraction, u_s and u_f the grain and fluid velocities,
//! p_f = p_h + p_e the fluid pressure (p_h its hydrostatic part, p_e the excess), p_s the
//! grains' contact pressure, P = p_f + p_s the total, β the drag per unit volume of the
//! `[coupling] drag` law:
//!
//! ```text
//! mixture     ρ_m Du/Dt = −∇P + ∇·(2η D(u)) + ρ_m g,   ∇·u = 0,
//!             u = φ u_s + (1 − φ) u_f,  ρ_m = φ ρ_s + (1 − φ) ρ_f,
//!             η = c (η_s(μ(I_m) + tan ψ, p_s) + η_f f(φ_p)) + (1 − c) η_f,
//! fluid       (1 − φ) ρ_f Du_f/Dt = −(1 − φ) ∇p_f + (1 − φ) ρ_f g − β (u_f − u_s),
//! grains      ∇·u_s = D = c |γ̇| tan ψ,  tan ψ = K (φ_p − φ_eq(I_m))  (Pailha & Pouliquen),
//!             ∂φ/∂t + ∇·(φ u_s) = 0,
//! contact     p_s = P − p_h − p_e ≥ 0 where φ_p ≥ φ_contact; p_s = 0 below,
//! ```
//!
//! c the material indicator of the interface (1 in the granular material, 0 in the clear
//! fluid) and φ_p = φ/c the packing inside the material. With the Darcy flux
//! q = (1 − φ)(u_f − u_s) the grains move at u_s = u − q and the fluid at
//! u_f = u + φ q/(1 − φ); the fluid equation, with Du_f/Dt ≈ ∂u/∂t + ∂w/∂t (the fluid
//! follows the mixture's acceleration, plus its own relative one), gives the flux
//!
//! ```text
//! q = m (ρ_f qⁿ/((1 − φ)Δt) − (∇p_h − ρ_f g) − ρ_f ∂u/∂t) − m ∇p_e
//! ```
//!
//! with the mobility m of [`mobility`] (drag and relative inertia implicit), and the mixture's
//! continuity ∇·u = 0 = ∇·u_s + ∇·q gives ∇·q = −D, the Poisson equation of the
//! [`pore_pressure`] stage for p_e. A dilating packing (D > 0, dense) sucks fluid in: p_e < 0,
//! p_s rises and the friction with it; a compacting one (D < 0, loose) expels fluid: p_e > 0,
//! p_s falls, down to 0 (liquefaction: the cell becomes fixed at p_e = P − p_h, the grains
//! settle through the fluid at the speed the drag allows).
//!
//! # Stages of one step
//!
//! ```text
//! properties       ρ_m, η, D, wall slip from φⁿ, cⁿ, uⁿ, p_sⁿ          (properties)
//! fluid            uⁿ⁺¹, Pⁿ⁺¹ of the mixture                           (grainlab::fluid)
//! pore_pressure    p_eⁿ⁺¹, qⁿ⁺¹ with the contact set (active set on p_s ≥ 0)
//! grains           u_s = uⁿ⁺¹ − qⁿ⁺¹
//! interface        cⁿ⁺¹, φⁿ⁺¹ carried by u_s                           (interface)
//! ```
//!
//! What is neglected: the momentum of the relative motion in the mixture equation (the
//! drift-flux approximation, of order φ (ρ_s − ρ_f) q against ρ_m u), the fluid's viscous
//! stress in its relative motion (Darcy number (d/L)² ≪ 1), and the grains' shear rate
//! relative to the mixture's (|γ̇| is the mixture's).
pub mod mobility;
pub mod pore_pressure;

use crate::properties::{self, Properties};
use grainlab::closures::suspension::SuspensionViscosity;
use grainlab::closures::DragLaw;
use grainlab::fluid::{face_densities, Velocity};
use grainlab::fluid::{Blocked, Boundaries, Boundary, SolveError, SolveInfo, SolverParams};
use grainlab::grid::{Grid2, Location};
use grainlab::rheology::pailha_pouliquen2009::{Dilatancy, Dilated};
pub use mobility::Medium;
pub use pore_pressure::{PoreInput, PorePressure};

/// Material fractions below this hold no packing (φ_p = 0).
pub const TRACE: f64 = 1e-12;

/// A cell holding less material than this is clear fluid to the pore-pressure stage (no
/// contact network, no relative motion): the traces the interface leaves in the fluid.
pub const MATERIAL_MIN: f64 = 1e-2;

/// Whether a cell of material fraction `c`, solid fraction `phi` has a contact network.
pub fn in_contact(phi: f64, c: f64, contact_fraction: f64) -> bool {
    c >= MATERIAL_MIN && packing(phi, c) >= contact_fraction
}

/// Largest number of passes (Newton on the dilatancy and the active set of liquefied cells)
/// of the pore-pressure stage per step.
pub const MAX_ACTIVE_SET_PASSES: usize = 16;

/// The passes stop when p_e moves by less than this fraction of the largest load.
pub const NEWTON_TOLERANCE: f64 = 1e-6;

/// The physics of the two-fluid model.
#[derive(Debug)]
pub struct Params {
    /// The drag law (`[coupling] drag`).
    pub drag: Box<dyn DragLaw>,
    /// Grain diameter, fluid density and viscosity.
    pub medium: Medium,
    /// Grain material density ρ_s (kg/m³).
    pub grain_density: f64,
    /// φ_contact: the packing at and above which the grains form a contact network.
    pub contact_fraction: f64,
    /// The dilatancy closure (none: D = 0, tan ψ = 0).
    pub dilatancy: Option<Dilatancy>,
    /// The suspension viscosity f(φ) of the interstitial fluid.
    pub suspension: Box<dyn SuspensionViscosity>,
}

/// The two-fluid state besides the mixture's velocity and pressure and the indicator c.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Solid fraction φ per cell.
    pub phi: Vec<f64>,
    /// Darcy flux q = (1 − φ)(u_f − u_s) on the faces (m/s).
    pub relative: Velocity,
    /// Grain velocity u_s on the faces (m/s).
    pub grains: Velocity,
    /// Excess pore pressure p_e per cell (Pa).
    pub p_excess: Vec<f64>,
    /// The grains' dilation rate D per cell (1/s): the properties stage's at the old contact
    /// pressure, then the pore-pressure stage's converged one.
    pub dilation: Vec<f64>,
}

impl State {
    /// The state of the solid fraction `phi` at rest.
    pub fn at_rest(grid: &Grid2, phi: Vec<f64>) -> State {
        State {
            phi,
            relative: Velocity::zeros(grid),
            grains: Velocity::zeros(grid),
            p_excess: vec![0.0; grid.len()],
            dilation: vec![0.0; grid.len()],
        }
    }
}

/// The packing φ_p = φ/c inside the material (0 where c ≤ [`TRACE`]).
pub fn packing(phi: f64, c: f64) -> f64 {
    if c > TRACE {
        (phi / c).min(1.0)
    } else {
        0.0
    }
}

/// The two-fluid part of a model: parameters, state and the pore-pressure system.
pub struct TwoFluid {
    /// Physics.
    pub params: Params,
    /// State.
    pub state: State,
    /// The hydrostatic fluid pressure p_h = ρ_f |g_z| (H − z) per cell (Pa; 0 at the top).
    pub p_hydro: Vec<f64>,
    pore: PorePressure,
}

/// What the pore-pressure stage did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PoreInfo {
    /// The last linear solve.
    pub solve: SolveInfo,
    /// Active-set passes.
    pub passes: usize,
    /// Cells without contact pressure (suspension or liquefied) after the last pass.
    pub fixed_cells: usize,
    /// The last pass's largest change of p_e over the largest load (below
    /// [`NEWTON_TOLERANCE`] unless the passes ran out).
    pub last_change: f64,
}

impl TwoFluid {
    /// The two-fluid part at rest with solid fraction `phi` on `grid`, gravity (g_x, g_z).
    pub fn new(
        grid: &Grid2,
        bc: &Boundaries,
        params: Params,
        phi: Vec<f64>,
        gravity: (f64, f64),
    ) -> Result<TwoFluid, SolveError> {
        let rho_f = params.medium.fluid_density;
        let top = grid.nz as f64 * grid.dz;
        let p_hydro = (0..grid.len())
            .map(|j| rho_f * gravity.1.abs() * (top - grid.zc(j / grid.nx)))
            .collect();
        Ok(TwoFluid {
            pore: PorePressure::new(grid, bc)?,
            state: State::at_rest(grid, phi),
            params,
            p_hydro,
        })
    }

    /// The contact pressure p_s = P − p_h − p_e per cell from the mixture pressure `p`.
    pub fn contact_pressure(&self, p: &[f64]) -> Vec<f64> {
        p.iter()
            .zip(&self.p_hydro)
            .zip(&self.state.p_excess)
            .map(|((p, h), e)| p - h - e)
            .collect()
    }

    /// The `properties` stage of the two-fluid model: ρ_m, η, the wall slip and the
    /// dilation rate D from c, φ, the mixture velocity and pressure of `inp`.
    pub fn properties(&mut self, inp: &properties::Inputs, props: &mut Properties) {
        let (grid, bc, c, rheology, mixture) = (inp.grid, inp.bc, inp.c, inp.rheology, inp.mixture);
        let pr = &self.params;
        let (rho_s, rho_f, eta_f) = (pr.grain_density, mixture.rho_fluid, mixture.eta_fluid);
        let p_s = self.contact_pressure(inp.p);
        props.shear = properties::shear_rates(grid, bc, c, inp.vel, props);
        let mut buoyant = vec![0.0; grid.len()];
        for cell in 0..grid.len() {
            let phi = self.state.phi[cell];
            let f = c[cell].clamp(0.0, 1.0);
            let phi_p = packing(phi, c[cell]);
            let shear = props.shear[cell];
            let state = rheology.grain.state(p_s[cell], shear, phi_p, eta_f);
            // The material's strength wherever it is packed (as the one-phase model, down to
            // its traces); the pore-pressure stage skips the traces (in_contact).
            let contact = phi_p >= pr.contact_fraction;
            let fluid = eta_f * pr.suspension.relative(phi_p.min(pr.contact_fraction));
            let (eta_contact, dilation) = match (contact, &pr.dilatancy) {
                (false, _) => (0.0, 0.0),
                (true, None) => (rheology.viscosity(&state), 0.0),
                (true, Some(d)) => {
                    let law = Dilated {
                        law: rheology.friction.as_ref(),
                        dilatancy: d,
                    };
                    (
                        rheology.viscosity_with(&law, &state),
                        f * d.dilation_rate(&state),
                    )
                }
            };
            let eta_g = (eta_contact + fluid).max(mixture.eta_min_grains);
            props.rho[cell] = phi * rho_s + (1.0 - phi) * rho_f;
            buoyant[cell] = phi * (rho_s - rho_f);
            props.eta[cell] = properties::mix(mixture, f, eta_g);
            self.state.dilation[cell] = dilation;
        }
        props.eta_corner = grainlab::fluid::corner_viscosity_harmonic(grid, bc, &props.eta);
        let slip = &mut props.slip;
        properties::wall_slip(grid, inp.vel, &p_s, &buoyant, inp.gravity, inp.walls, slip);
    }

    /// The `pore_pressure` and `grains` stages: p_e and q from the mixture velocity before
    /// (`old`) and after (`new`) the fluid stage, its new pressure `p` and the shear rates of
    /// the properties stage, then u_s = u − q.
    #[allow(clippy::too_many_arguments)]
    pub fn pore_pressure(
        &mut self,
        grid: &Grid2,
        bc: &Boundaries,
        c: &[f64],
        old: &Velocity,
        new: &Velocity,
        p: &[f64],
        shear: &[f64],
        gravity: (f64, f64),
        blocked: Option<&Blocked>,
        dt: f64,
        solver: &SolverParams,
    ) -> Result<PoreInfo, SolveError> {
        let pr = &self.params;
        let rho_f = pr.medium.fluid_density;
        let phi_contact = pr.contact_fraction;
        let phi_f = mobility::face_fractions(grid, bc, &self.state.phi);
        let m = mobility::face_mobility(
            grid,
            &phi_f,
            &self.state.relative,
            &pr.medium,
            pr.drag.as_ref(),
            dt,
        );
        // The explicit flux q₀ = m (ρ_f qⁿ/((1 − φ)Δt) − (∇p_h − ρ_f g) − ρ_f ∂u/∂t).
        let (bx, bz) = self.hydrostatic_imbalance(grid, bc, gravity);
        let q0 = |m: &[f64], phi: &[f64], qn: &[f64], b: &[f64], un: &[f64], uo: &[f64]| {
            (0..m.len())
                .map(|f| {
                    let inertia = if phi[f] > MATERIAL_MIN * phi_contact {
                        rho_f * qn[f] / ((1.0 - phi[f]).max(grainlab::twophase::EPS_MIN) * dt)
                    } else {
                        0.0
                    };
                    m[f] * (inertia - b[f] - rho_f * (un[f] - uo[f]) / dt)
                })
                .collect::<Vec<f64>>()
        };
        let q = &self.state.relative;
        let ex = q0(&m.0, &phi_f.0, &q.u, &bx, &new.u, &old.u);
        let ez = q0(&m.1, &phi_f.1, &q.w, &bz, &new.w, &old.w);
        // The load the fluid carries where the grains have no contact: p_e = P − p_h.
        let total: Vec<f64> = p.iter().zip(&self.p_hydro).map(|(p, h)| p - h).collect();
        let mut fixed: Vec<Option<f64>> = (0..grid.len())
            .map(|j| {
                (!in_contact(self.state.phi[j], c[j], pr.contact_fraction)).then_some(total[j])
            })
            .collect();
        let mut p_e = self.state.p_excess.clone();
        let mut flux = Velocity::zeros(grid);
        let mut info = PoreInfo::default();
        let scale = total.iter().fold(1.0_f64, |a, b| a.max(b.abs()));
        let (mut rate, mut stiffness) = (vec![0.0; grid.len()], vec![0.0; grid.len()]);
        for pass in 1..=MAX_ACTIVE_SET_PASSES {
            // Newton on the dilatancy, D(p_e) ≈ D(p_k) + D'(p_k)(p_e − p_k).
            for j in 0..grid.len() {
                let p_s = total[j] - p_e[j];
                let (d, tangent) = self.dilatancy_at(j, c[j], p_s, shear);
                // Newton's tangent; at p_s ≤ 0 (tangent 0, D = c |γ̇| K φ_p) the chord to a
                // small p_s, so that a cell at zero contact pressure still answers.
                let slope = if p_s > 0.0 {
                    tangent
                } else {
                    let floor = (1e-2 * total[j].abs()).max(1.0);
                    let (d1, _) = self.dilatancy_at(j, c[j], floor, shear);
                    ((d - d1) / floor).max(0.0)
                };
                rate[j] = d - slope * p_e[j];
                stiffness[j] = slope;
            }
            let inp = PoreInput {
                mobility: (&m.0, &m.1),
                explicit: (&ex, &ez),
                dilation: &rate,
                stiffness: Some(&stiffness),
                fixed: &fixed,
                blocked,
                inflow: None,
            };
            let before = p_e.clone();
            info.solve = self.pore.solve(&inp, solver, &mut p_e, &mut flux)?;
            info.passes = pass;
            // D(p_s) is convex and falls with p_s, so a Newton pass from above the root can
            // overshoot past p_s = 0: a cell whose dilatancy answers (D' > 0 or D > 0) keeps at
            // least half its contact pressure per pass (from the left of the root the passes
            // converge monotonically); one that cannot answer (unsheared) and would carry
            // less than nothing is liquefied, p_e = P − p_h for the rest of the step (active
            // set).
            let mut changed = false;
            for j in 0..grid.len() {
                if fixed[j].is_some() {
                    continue;
                }
                if stiffness[j] == 0.0 && rate[j] <= 0.0 {
                    if p_e[j] > total[j] {
                        fixed[j] = Some(total[j]);
                        p_e[j] = total[j];
                        changed = true;
                    }
                } else {
                    let cap = total[j] - 0.5 * (total[j] - before[j]).max(0.0);
                    if p_e[j] > cap {
                        p_e[j] = cap;
                    }
                }
            }
            let moved = p_e
                .iter()
                .zip(&before)
                .fold(0.0_f64, |a, (x, y)| a.max((x - y).abs()));
            info.last_change = moved / scale;
            // Without dilatancy the system does not depend on p_e: one pass per active set.
            let linear = self.params.dilatancy.is_none();
            if !changed && (linear || moved <= NEWTON_TOLERANCE * scale) {
                break;
            }
        }
        for j in 0..grid.len() {
            self.state.dilation[j] = rate[j] + stiffness[j] * p_e[j];
        }
        info.fixed_cells = fixed.iter().filter(|f| f.is_some()).count();
        // No relative motion where there are no grains (or their traces only).
        let clear = |phi: f64| phi <= MATERIAL_MIN * phi_contact;
        for (v, phi) in flux.u.iter_mut().zip(&phi_f.0) {
            if clear(*phi) {
                *v = 0.0;
            }
        }
        for (v, phi) in flux.w.iter_mut().zip(&phi_f.1) {
            if clear(*phi) {
                *v = 0.0;
            }
        }
        let s = &mut self.state;
        s.p_excess = p_e;
        s.grains = Velocity {
            u: new.u.iter().zip(&flux.u).map(|(u, q)| u - q).collect(),
            w: new.w.iter().zip(&flux.w).map(|(w, q)| w - q).collect(),
        };
        s.relative = flux;
        Ok(info)
    }

    /// D and ∂D/∂p_e of cell `j` (material fraction `c`) at the contact pressure `p_s`: the
    /// dilatancy law's c |γ̇| tan ψ and its slope −c ∂(|γ̇| tan ψ)/∂p_s; 0 without dilatancy
    /// or contact network.
    fn dilatancy_at(&self, j: usize, c: f64, p_s: f64, shear: &[f64]) -> (f64, f64) {
        let pr = &self.params;
        let Some(dil) = pr.dilatancy.as_ref() else {
            return (0.0, 0.0);
        };
        let phi = self.state.phi[j];
        if !in_contact(phi, c, pr.contact_fraction) {
            return (0.0, 0.0);
        }
        let state = grainlab::rheology::State {
            pressure: p_s,
            shear_rate: shear[j],
            solid_fraction: packing(phi, c),
            fluid_viscosity: pr.medium.fluid_viscosity,
            pore_pressure: 0.0,
            diameter: pr.medium.diameter,
            grain_density: pr.grain_density,
        };
        let f = c.clamp(0.0, 1.0);
        (
            f * dil.dilation_rate(&state),
            -f * dil.dilation_rate_slope(&state),
        )
    }

    /// `e`, a failure of the pore-pressure stage in the step that started at `time`, as the
    /// core's [`grainlab::Error::Solver`] naming the stage and the cell (the system's rows are
    /// the cells).
    pub fn failure(grid: &Grid2, e: &SolveError, time: f64) -> grainlab::Error {
        let location = match e {
            SolveError::NonFinite { row, .. } if *row < grid.len() => {
                let (i, k) = (row % grid.nx, row / grid.nx);
                format!(
                    "cell ({i}, {k}) (x = {:.4e} m, z = {:.4e} m)",
                    grid.xc(i),
                    grid.zc(k)
                )
            }
            _ => format!("the grid ({} x {} cells)", grid.nx, grid.nz),
        };
        grainlab::Error::Solver {
            stage: "pore pressure".into(),
            location,
            time,
            message: e.to_string(),
        }
    }

    /// ∇p_h − ρ_f g on the x and z faces (0 where gravity is along z and p_h its discrete
    /// balance; −ρ_f g_x along x on a tilted, periodic domain).
    fn hydrostatic_imbalance(
        &self,
        grid: &Grid2,
        bc: &Boundaries,
        gravity: (f64, f64),
    ) -> (Vec<f64>, Vec<f64>) {
        let rho_f = self.params.medium.fluid_density;
        let ph = &self.p_hydro;
        let mut bx = vec![-rho_f * gravity.0; grid.len_at(Location::FaceX)];
        for k in 0..grid.nz {
            for i in 1..grid.nx {
                let f = grid.idx_at(Location::FaceX, i, k);
                bx[f] += (ph[grid.idx(i, k)] - ph[grid.idx(i - 1, k)]) / grid.dx;
            }
        }
        let mut bz = vec![-rho_f * gravity.1; grid.len_at(Location::FaceZ)];
        for k in 1..=grid.nz {
            for i in 0..grid.nx {
                let f = grid.idx_at(Location::FaceZ, i, k);
                let above = if k < grid.nz {
                    ph[grid.idx(i, k)]
                } else if bc.top == Boundary::Open {
                    0.0
                } else {
                    bz[f] = 0.0;
                    continue;
                };
                let h = if k < grid.nz { grid.dz } else { 0.5 * grid.dz };
                bz[f] += (above - ph[grid.idx(i, k - 1)]) / h;
            }
        }
        (bx, bz)
    }

    /// The superficial fluid velocity (1 − φ) u_f = u_V − φ u_s on the faces, with
    /// u_V = u_s + q the volume-averaged velocity.
    pub fn superficial_fluid(&self, grid: &Grid2, bc: &Boundaries) -> Velocity {
        let (px, pz) = face_densities(grid, bc, &self.state.phi);
        let (us, q) = (&self.state.grains, &self.state.relative);
        let on = |us: &[f64], q: &[f64], phi: &[f64]| -> Vec<f64> {
            (0..us.len())
                .map(|f| us[f] + q[f] - phi[f] * us[f])
                .collect()
        };
        Velocity {
            u: on(&us.u, &q.u, &px),
            w: on(&us.w, &q.w, &pz),
        }
    }

    /// The mean excess pore pressure over the floor cells whose centre is at x ≤ `x_max`
    /// (at least the first cell) (Pa).
    pub fn basal_excess(&self, grid: &Grid2, x_max: f64) -> f64 {
        let cells: Vec<usize> = (0..grid.nx)
            .filter(|&i| i == 0 || grid.xc(i) <= x_max)
            .collect();
        cells
            .iter()
            .map(|&i| self.state.p_excess[grid.idx(i, 0)])
            .sum::<f64>()
            / cells.len() as f64
    }
}
