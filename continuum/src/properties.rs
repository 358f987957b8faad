//! The `properties` stage: density, viscosity and wall slip of the two-phase mixture from the
//! grain fraction c, the velocity and the pressure of the previous step.
//!
//! - Grain phase: bulk density ρ_g = φ0 ρ_s, viscosity η_g = μ p⁺/|γ̇| regularised
//!   ([`grainlab::rheology`]: the friction law and the regularisation of the case file, read
//!   at the state p_s = p⁺, |γ̇|, φ = φ0, η_f of the ambient fluid, d, ρ_s; no pore pressure),
//!   p⁺ = max(p, 0), floored at η_min (default ρ_g sqrt(g d³),
//!   Lagrée et al.'s floor, which only matters within a small fraction of d of a free
//!   surface where p → 0).
//! - Shear rate at the cell centres, |γ̇| = sqrt(2 D:D) = sqrt(2 D_xx² + 2 D_zz² + γ_xz²),
//!   with D_xx, D_zz from the cell's faces and γ_xz = ∂u/∂z + ∂w/∂x the mean of the cell's
//!   four corners, each multiplied by the smallest grain fraction w of the cells around it:
//!   the grains' own shear rate, a corner on the grain surface (w = 0) counting as the
//!   stress-free surface it is (γ_xz = 0) rather than as the slip of the ambient fluid over
//!   the grains (with the plain mean, the top grain cells of the Bagnold test under air
//!   shear 14 % too fast at 16 cells per layer). At a wall corner γ_xz is the wall stress of the previous step divided by
//!   the viscosity there, κ (u₀ − U)/η (2(u₀ − U)/h at a no-slip wall, 0 at a free-slip one);
//!   at an open top 0.
//! - Mixed cells (c clamped to [0, 1]): ρ = c ρ_g + (1 − c) ρ_f, exact for the mass; η by
//!   the harmonic rule 1/η = c/η_g + (1 − c)/η_f (Lagrée, Staron & Popinet 2011: stresses
//!   carried across the interface see the layers in series) or the arithmetic one
//!   η = c η_g + (1 − c) η_f ([`Mixing`]; the default is arithmetic, the rule of
//!   Lagrée's later Basilisk version: the harmonic rule makes every partly filled cell as
//!   weak as the air, so that thin layers one or two cells thick flow like a liquid and the
//!   runout of the small collapse is too long by a factor two). Corner viscosities: harmonic mean of the cells
//!   around the corner ([`grainlab::fluid::corner_viscosity_harmonic`]).
//! - Walls ([`WallLaw`]): no slip (β = ∞), free slip (β = 0) or Coulomb friction
//!   τ = μ_w p⁺ u/|u|, linearised as β = μ_w p⁺ / max(|u|, u_ε) with the wall's p⁺ and the
//!   tangential velocity of the previous step (τ = μ_w p⁺ once sliding faster than u_ε,
//!   a viscous drag β u below), acting on the first tangential velocity
//!   ([`SlipMode::Friction`]: the grains touching the floor carry the friction, whatever the
//!   viscosity of their half cell).
use grainlab::fluid::{
    corner_viscosity_harmonic, fold_corners, Boundaries, Boundary, Slip, SlipMode, Velocity,
};
use grainlab::grid::{Grid2, Location};
use grainlab::rheology::spec::Mixing;
use grainlab::rheology::Rheology;

/// The two phases.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mixture {
    /// Bulk density of the grain phase, φ0 ρ_s (kg/m³).
    pub rho_grains: f64,
    /// Ambient fluid density (kg/m³).
    pub rho_fluid: f64,
    /// Ambient fluid viscosity (Pa s).
    pub eta_fluid: f64,
    /// Smallest viscosity of the grain phase (Pa s), where p → 0 at a free surface.
    pub eta_min_grains: f64,
    /// Viscosity rule of mixed cells.
    pub mixing: Mixing,
}

/// Friction law of the walls (floor and sides).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WallLaw {
    /// β = ∞.
    NoSlip,
    /// β = 0.
    FreeSlip,
    /// β = μ_w p⁺ / max(|u|, u_ε).
    Coulomb {
        /// μ_w.
        friction: f64,
        /// u_ε (m/s).
        creep_speed: f64,
    },
}

/// The output of the properties stage (also the state it reads back next step: the
/// previous corner viscosities and slip make the wall strain rates).
#[derive(Debug, Clone, PartialEq)]
pub struct Properties {
    /// ρ per cell (kg/m³).
    pub rho: Vec<f64>,
    /// η per cell (Pa s).
    pub eta: Vec<f64>,
    /// η per corner (Pa s).
    pub eta_corner: Vec<f64>,
    /// |γ̇| per cell (1/s).
    pub shear: Vec<f64>,
    /// Wall slip coefficients.
    pub slip: Slip,
}

impl Properties {
    /// Properties of a mixture at rest: filled in by the first [`update`].
    pub fn new(grid: &Grid2) -> Properties {
        Properties {
            rho: vec![0.0; grid.len()],
            eta: vec![1.0; grid.len()],
            eta_corner: vec![1.0; (grid.nx + 1) * (grid.nz + 1)],
            shear: vec![0.0; grid.len()],
            slip: Slip::no_slip(grid),
        }
    }
}

/// γ_xz = ∂u/∂z + ∂w/∂x at every corner (index k (nx + 1) + i), with the wall rule of the
/// module doc using the previous `eta_corner` and `slip`.
fn corner_shear(grid: &Grid2, bc: &Boundaries, vel: &Velocity, prev: &Properties) -> Vec<f64> {
    let (nx, nz) = (grid.nx, grid.nz);
    let (dx, dz) = (grid.dx, grid.dz);
    let u = |i: usize, k: usize| vel.u[grid.idx_at(Location::FaceX, i, k)];
    let w = |i: usize, k: usize| vel.w[grid.idx_at(Location::FaceZ, i, k)];
    let corner = |i: usize, k: usize| k * (nx + 1) + i;
    let wall = |inside: f64, wall_velocity: f64, beta: f64, eta: f64, h: f64| {
        prev.slip.conductance(eta, beta, h) * (inside - wall_velocity) / eta
    };
    let periodic = bc.periodic_x();
    let mut out = vec![0.0; (nx + 1) * (nz + 1)];
    for k in 0..=nz {
        for i in 0..=nx {
            let n = corner(i, k);
            let eta = prev.eta_corner[n];
            let side = !periodic && (i == 0 || i == nx);
            let du_dz = if side {
                0.0 // u = 0 on the side walls
            } else if k == 0 {
                wall(
                    u(i, 0),
                    bc.bottom.wall_velocity(),
                    prev.slip.bottom[i],
                    eta,
                    dz,
                )
            } else if k == nz {
                match bc.top {
                    Boundary::Open => 0.0,
                    b => -wall(u(i, nz - 1), b.wall_velocity(), prev.slip.top[i], eta, dz),
                }
            } else {
                (u(i, k) - u(i, k - 1)) / dz
            };
            let dw_dx = if k == 0 || (k == nz && bc.top != Boundary::Open) {
                0.0 // w = 0 on the floor and a top wall
            } else if periodic {
                (w(i % nx, k) - w((i + nx - 1) % nx, k)) / dx
            } else if i == 0 {
                wall(w(0, k), bc.left.wall_velocity(), prev.slip.left[k], eta, dx)
            } else if i == nx {
                -wall(
                    w(nx - 1, k),
                    bc.right.wall_velocity(),
                    prev.slip.right[k],
                    eta,
                    dx,
                )
            } else {
                (w(i, k) - w(i - 1, k)) / dx
            };
            out[n] = du_dz + dw_dx;
        }
    }
    out
}

/// The weight of each corner in the grains' shear rate: the smallest grain fraction of the
/// cells around it (clamped to [0, 1]).
fn corner_weights(grid: &Grid2, bc: &Boundaries, c: &[f64]) -> Vec<f64> {
    fold_corners(grid, bc, c, 1.0, |w, v| w.min(v.clamp(0.0, 1.0)))
}

/// The grains' γ_xz at a cell centre from its four corners (γ, weight): ¼ Σ w γ. A corner
/// that touches the ambient fluid (w → 0) counts as a stress-free surface, γ = 0, as at an
/// open top; inside the grains (w = 1) this is the plain mean.
fn grain_side_mean(corners: [(f64, f64); 4]) -> f64 {
    0.25 * corners.iter().map(|c| c.0 * c.1).sum::<f64>()
}

/// What the properties stage reads: the scene, the state of the previous step and the laws.
#[derive(Debug, Clone, Copy)]
pub struct Inputs<'a> {
    /// The grid.
    pub grid: &'a Grid2,
    /// Its boundaries.
    pub bc: &'a Boundaries,
    /// Material (grain) fraction c per cell.
    pub c: &'a [f64],
    /// Velocity of the previous step.
    pub vel: &'a Velocity,
    /// Pressure of the previous step (Pa).
    pub p: &'a [f64],
    /// The grains' rheology.
    pub rheology: &'a Rheology,
    /// The two phases.
    pub mixture: &'a Mixture,
    /// Wall friction.
    pub walls: &'a WallLaw,
    /// Gravity (g_x, g_z) (m/s²).
    pub gravity: (f64, f64),
}

/// The properties stage: fills `props` from c, the velocity and the pressure p (of the
/// previous step).
pub fn update(inp: &Inputs, props: &mut Properties) {
    let Inputs {
        grid,
        bc,
        c,
        vel,
        p,
        rheology,
        mixture,
        walls,
        gravity,
    } = *inp;
    props.shear = shear_rates(grid, bc, c, vel, props);
    let m = mixture;
    let grain = rheology.grain;
    let phi = m.rho_grains / grain.density;
    for cell in 0..grid.len() {
        let shear = props.shear[cell];
        let state = grain.state(p[cell], shear, phi, m.eta_fluid);
        let eta_g = rheology.viscosity(&state).max(m.eta_min_grains);
        let f = c[cell].clamp(0.0, 1.0);
        props.rho[cell] = f * m.rho_grains + (1.0 - f) * m.rho_fluid;
        props.eta[cell] = mix(m, f, eta_g);
    }
    props.eta_corner = corner_viscosity_harmonic(grid, bc, &props.eta);
    wall_slip(grid, vel, p, &props.rho, gravity, walls, &mut props.slip);
    if matches!(walls, WallLaw::Coulomb { .. }) {
        share_wall_friction(grid, c, m.eta_fluid, grain.diameter, &mut props.slip);
    }
}

/// The mean of `at` over the cells (one or two) along a wall next to its face `j` of `n`.
fn along_wall(j: usize, n: usize, at: &dyn Fn(usize) -> f64) -> f64 {
    if j == 0 {
        at(0)
    } else if j == n {
        at(n - 1)
    } else {
        0.5 * (at(j - 1) + at(j))
    }
}

/// The Coulomb friction of the walls acts on the grains in contact with them only: on every
/// wall face,
///
/// ```text
/// κ = w β + (1 − w) 2 η_f / h,    w = min(1, t / d),    t = h Σ_k Π_{j ≤ k} c_j
/// ```
///
/// with β the Coulomb coefficient of [`wall_slip`], 2 η_f/h the no-slip conductance of the
/// ambient fluid over the half cell h/2 (h the spacing normal to the wall), and w the share
/// of the wall the grains press on: t is the thickness of grains joined to the wall, the
/// grain fractions c_j of the cells in a line away from it (k = 0 at the wall) counted only
/// through the grains of the cells between them and the wall, and a layer thinner than one
/// grain diameter d presses in proportion t/d (the mean of the one or two lines next to the
/// face, as for the wall pressure). A thick deposit, a front and a tongue of at least one
/// grain have w = 1 (the friction μ_w p_w of the whole wall pressure, as before); a wall
/// under the ambient fluid, or under fluid with grains above it, has w = 0: the fluid's
/// no-slip wall. Without it the floor under the ambient fluid was frictional too, with the
/// fluid's own pressure (its hydrostatic head, or the weight of grains above it): β ≈ μ_w
/// p/u_ε ~ 10⁴ Pa s m⁻¹ held the air of the first row of cells still where its no-slip
/// resistance is ~10⁻² Pa s m⁻¹, so that the front could not push that air away, climbed
/// over it and slid on it without friction (issue 13: the detached layer of the Coulomb-base
/// collapse, docs/resolution.md, continuum/tests/physics/front_jump.rs).
pub fn share_wall_friction(
    grid: &Grid2,
    c: &[f64],
    eta_fluid: f64,
    diameter: f64,
    slip: &mut Slip,
) {
    let (nx, nz) = (grid.nx, grid.nz);
    let frac = |i: usize, k: usize| c[grid.idx(i, k)].clamp(0.0, 1.0);
    // w of a line of cells `at(0), at(1), …` (n of them) of spacing h away from the wall.
    let contact = |n: usize, h: f64, at: &dyn Fn(usize) -> f64| {
        let (mut joined, mut t) = (1.0, 0.0);
        for j in 0..n {
            joined *= at(j);
            t += joined * h;
            if joined < 1e-12 || t >= diameter {
                break;
            }
        }
        (t / diameter).min(1.0)
    };
    let floor: Vec<f64> = (0..nx)
        .map(|i| contact(nz, grid.dz, &|k| frac(i, k)))
        .collect();
    let top: Vec<f64> = (0..nx)
        .map(|i| contact(nz, grid.dz, &|k| frac(i, nz - 1 - k)))
        .collect();
    let left: Vec<f64> = (0..nz)
        .map(|k| contact(nx, grid.dx, &|i| frac(i, k)))
        .collect();
    let right: Vec<f64> = (0..nz)
        .map(|k| contact(nx, grid.dx, &|i| frac(nx - 1 - i, k)))
        .collect();
    let share = |beta: &mut f64, w: f64, h: f64| {
        *beta = w * *beta + (1.0 - w) * 2.0 * eta_fluid / h;
    };
    for i in 0..=nx {
        share(
            &mut slip.bottom[i],
            along_wall(i, nx, &|ii| floor[ii]),
            grid.dz,
        );
        share(&mut slip.top[i], along_wall(i, nx, &|ii| top[ii]), grid.dz);
    }
    for k in 0..=nz {
        share(
            &mut slip.left[k],
            along_wall(k, nz, &|kk| left[kk]),
            grid.dx,
        );
        share(
            &mut slip.right[k],
            along_wall(k, nz, &|kk| right[kk]),
            grid.dx,
        );
    }
}

/// The viscosity of a cell holding the fraction `f` of grains of viscosity `eta_g` and the
/// rest of the ambient fluid, by the mixture's rule.
pub fn mix(m: &Mixture, f: f64, eta_g: f64) -> f64 {
    match m.mixing {
        Mixing::Harmonic => 1.0 / (f / eta_g + (1.0 - f) / m.eta_fluid),
        Mixing::Arithmetic => f * eta_g + (1.0 - f) * m.eta_fluid,
    }
}

/// The grains' |γ̇| = sqrt(2 D_xx² + 2 D_zz² + γ_xz²) per cell (module doc), with the wall
/// rule reading the previous `prev`.
pub fn shear_rates(
    grid: &Grid2,
    bc: &Boundaries,
    c: &[f64],
    vel: &Velocity,
    prev: &Properties,
) -> Vec<f64> {
    let (nx, nz) = (grid.nx, grid.nz);
    let gamma = corner_shear(grid, bc, vel, prev);
    let u = |i: usize, k: usize| vel.u[grid.idx_at(Location::FaceX, i, k)];
    let w = |i: usize, k: usize| vel.w[grid.idx_at(Location::FaceZ, i, k)];
    let corner = |i: usize, k: usize| gamma[k * (nx + 1) + i];
    let weight = corner_weights(grid, bc, c);
    let mut out = vec![0.0; grid.len()];
    for k in 0..nz {
        for i in 0..nx {
            let dxx = (u(i + 1, k) - u(i, k)) / grid.dx;
            let dzz = (w(i, k + 1) - w(i, k)) / grid.dz;
            let gxz = grain_side_mean(
                [(i, k), (i + 1, k), (i, k + 1), (i + 1, k + 1)]
                    .map(|(a, b)| (corner(a, b), weight[b * (nx + 1) + a])),
            );
            out[grid.idx(i, k)] = (2.0 * dxx * dxx + 2.0 * dzz * dzz + gxz * gxz).sqrt();
        }
    }
    out
}

/// The slip coefficients of the walls from the law, the wall pressures `p` (the grains'
/// contact pressure) and the tangential velocities. The pressure on a wall is the hydrostatic extrapolation of the cell-centre
/// pressure over the half cell, p_w = p⁺ + ρ |g_n| h/2 (g_n the gravity normal to the wall):
/// without it a layer one cell thick would press on the floor with half its weight.
#[allow(clippy::too_many_arguments)]
pub fn wall_slip(
    grid: &Grid2,
    vel: &Velocity,
    p: &[f64],
    rho: &[f64],
    gravity: (f64, f64),
    walls: &WallLaw,
    slip: &mut Slip,
) {
    let (nx, nz) = (grid.nx, grid.nz);
    let (friction, creep) = match *walls {
        WallLaw::NoSlip => {
            *slip = Slip::no_slip(grid);
            return;
        }
        WallLaw::FreeSlip => {
            *slip = Slip::uniform(grid, 0.0);
            return;
        }
        WallLaw::Coulomb {
            friction,
            creep_speed,
        } => (friction, creep_speed),
    };
    slip.mode = SlipMode::Friction;
    let p_plus = |i: usize, k: usize| p[grid.idx(i, k)].max(0.0);
    let floor = |i: usize| p_plus(i, 0) + 0.5 * rho[grid.idx(i, 0)] * gravity.1.abs() * grid.dz;
    let side =
        |i: usize, k: usize| p_plus(i, k) + 0.5 * rho[grid.idx(i, k)] * gravity.0.abs() * grid.dx;
    let wall_p = along_wall;
    let beta = |p: f64, v: f64| friction * p / v.abs().max(creep);
    for i in 0..=nx {
        let pb = wall_p(i, nx, &floor);
        slip.bottom[i] = beta(pb, vel.u[grid.idx_at(Location::FaceX, i, 0)]);
        let pt = wall_p(i, nx, &|ii| p_plus(ii, nz - 1));
        slip.top[i] = beta(pt, vel.u[grid.idx_at(Location::FaceX, i, nz - 1)]);
    }
    for k in 0..=nz {
        let pl = wall_p(k, nz, &|kk| side(0, kk));
        slip.left[k] = beta(pl, vel.w[grid.idx_at(Location::FaceZ, 0, k)]);
        let pr = wall_p(k, nz, &|kk| side(nx - 1, kk));
        slip.right[k] = beta(pr, vel.w[grid.idx_at(Location::FaceZ, nx - 1, k)]);
    }
}
