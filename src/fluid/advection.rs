//! The explicit stages: `advection` of momentum, `acceleration` by body forces and the old
//! pressure, and the advective CFL time step.
//!
//! Advection is in advective form, u* = uⁿ − Δt (a ∂_x q + b ∂_z q) for q = u on the x faces
//! (a = u, b = the mean of the four surrounding w) and q = w on the z faces (a = the mean of
//! the four surrounding u, b = w). Each derivative is (q_{+½} − q_{−½})/h with the half-point
//! values reconstructed upwind with minmod-limited slopes (MUSCL): second order where q is
//! smooth, no new extremum at a jump. Values beyond the domain: a wall reflects the normal
//! component (−q) and gives the tangential one the no-slip ghost 2U − q; an open top repeats
//! the last value; periodic x wraps.
use super::boundary::{Blocked, Boundaries, Boundary};
use super::projection::gradient_step;
use super::Velocity;
use crate::grid::{Grid2, Location};

/// Limited slope: the smaller of the two one-sided differences when they agree in sign, else 0.
fn minmod(a: f64, b: f64) -> f64 {
    if a * b <= 0.0 {
        0.0
    } else if a.abs() < b.abs() {
        a
    } else {
        b
    }
}

/// a ∂q/∂x from five values q[−2..=2] around the point, spacing h, upwinded by the sign of a.
fn upwind_derivative(a: f64, q: [f64; 5], h: f64) -> f64 {
    let [qm2, qm1, q0, qp1, qp2] = q;
    let (hi, lo) = if a >= 0.0 {
        (
            q0 + 0.5 * minmod(q0 - qm1, qp1 - q0),
            qm1 + 0.5 * minmod(qm1 - qm2, q0 - qm1),
        )
    } else {
        (
            qp1 - 0.5 * minmod(qp1 - q0, qp2 - qp1),
            q0 - 0.5 * minmod(q0 - qm1, qp1 - q0),
        )
    };
    a * (hi - lo) / h
}

/// Reads the velocity with the ghost values of the boundaries.
struct Ghosts<'a> {
    g: &'a Grid2,
    bc: &'a Boundaries,
    v: &'a Velocity,
}

impl Ghosts<'_> {
    fn u(&self, i: isize, k: isize) -> f64 {
        let (nx, nz) = (self.g.nx as isize, self.g.nz as isize);
        if k < 0 {
            return 2.0 * self.bc.bottom.wall_velocity() - self.u(i, -k - 1);
        }
        if k >= nz {
            return match self.bc.top {
                Boundary::Open => self.u(i, nz - 1),
                b => 2.0 * b.wall_velocity() - self.u(i, 2 * nz - 1 - k),
            };
        }
        let i = if self.bc.periodic_x() {
            i.rem_euclid(nx)
        } else if i < 0 {
            return -self.u(-i, k);
        } else if i > nx {
            return -self.u(2 * nx - i, k);
        } else {
            i
        };
        self.v.u[self.g.idx_at(Location::FaceX, i as usize, k as usize)]
    }

    fn w(&self, i: isize, k: isize) -> f64 {
        let (nx, nz) = (self.g.nx as isize, self.g.nz as isize);
        if k < 0 {
            return -self.w(i, -k);
        }
        if k > nz {
            return match self.bc.top {
                Boundary::Open => self.w(i, nz),
                _ => -self.w(i, 2 * nz - k),
            };
        }
        let i = if self.bc.periodic_x() {
            i.rem_euclid(nx)
        } else if i < 0 {
            return 2.0 * self.bc.left.wall_velocity() - self.w(-i - 1, k);
        } else if i >= nx {
            return 2.0 * self.bc.right.wall_velocity() - self.w(2 * nx - 1 - i, k);
        } else {
            i
        };
        self.v.w[self.g.idx_at(Location::FaceZ, i as usize, k as usize)]
    }
}

/// Layers of ghost values around each velocity component in [`Padded`]: the widest stencil
/// reaches two values past the last face.
const PAD: isize = 2;

/// The velocity with [`PAD`] layers of [`Ghosts`] values around each component, so that the
/// stencils read every value, ghost or not, without boundary branches (each value is
/// [`Ghosts`]' own, so the advection's arithmetic is unchanged bit for bit).
struct Padded {
    u: Vec<f64>,
    w: Vec<f64>,
    /// Row lengths of `u` and `w`.
    su: usize,
    sw: usize,
}

impl Padded {
    fn new(gh: &Ghosts) -> Padded {
        let (nx, nz) = (gh.g.nx as isize, gh.g.nz as isize);
        let u = (-PAD..nz + PAD)
            .flat_map(|k| (-PAD..=nx + PAD).map(move |i| gh.u(i, k)))
            .collect();
        let w = (-PAD..=nz + PAD)
            .flat_map(|k| (-PAD..nx + PAD).map(move |i| gh.w(i, k)))
            .collect();
        Padded {
            u,
            w,
            su: (nx + 1 + 2 * PAD) as usize,
            sw: (nx + 2 * PAD) as usize,
        }
    }

    /// [`Ghosts::u`] for −2 ≤ i ≤ nx + 2, −2 ≤ k ≤ nz + 1.
    #[inline(always)]
    fn u(&self, i: isize, k: isize) -> f64 {
        self.u[(k + PAD) as usize * self.su + (i + PAD) as usize]
    }

    /// [`Ghosts::w`] for −2 ≤ i ≤ nx + 1, −2 ≤ k ≤ nz + 2.
    #[inline(always)]
    fn w(&self, i: isize, k: isize) -> f64 {
        self.w[(k + PAD) as usize * self.sw + (i + PAD) as usize]
    }
}

/// The `advection` stage: u* = uⁿ − Δt (uⁿ·∇)uⁿ on every face that is not a wall (the open
/// top faces included). Wall faces keep their value.
pub fn advection(grid: &Grid2, bc: &Boundaries, vel: &Velocity, dt: f64) -> Velocity {
    let gh = Padded::new(&Ghosts {
        g: grid,
        bc,
        v: vel,
    });
    let (nx, nz) = (grid.nx, grid.nz);
    let (dx, dz) = (grid.dx, grid.dz);
    let mut out = vel.clone();
    for k in 0..nz as isize {
        for i in 0..=nx as isize {
            if !bc.periodic_x() && (i == 0 || i == nx as isize) {
                continue;
            }
            let a = gh.u(i, k);
            let b = 0.25 * (gh.w(i - 1, k) + gh.w(i, k) + gh.w(i - 1, k + 1) + gh.w(i, k + 1));
            let along_x = [-2, -1, 0, 1, 2].map(|d| gh.u(i + d, k));
            let along_z = [-2, -1, 0, 1, 2].map(|d| gh.u(i, k + d));
            let f = grid.idx_at(Location::FaceX, i as usize, k as usize);
            out.u[f] =
                a - dt * (upwind_derivative(a, along_x, dx) + upwind_derivative(b, along_z, dz));
        }
    }
    let top = if bc.top == Boundary::Open { nz } else { nz - 1 };
    for k in 1..=top as isize {
        for i in 0..nx as isize {
            let a = 0.25 * (gh.u(i, k - 1) + gh.u(i + 1, k - 1) + gh.u(i, k) + gh.u(i + 1, k));
            let b = gh.w(i, k);
            let along_x = [-2, -1, 0, 1, 2].map(|d| gh.w(i + d, k));
            let along_z = [-2, -1, 0, 1, 2].map(|d| gh.w(i, k + d));
            let f = grid.idx_at(Location::FaceZ, i as usize, k as usize);
            out.w[f] =
                b - dt * (upwind_derivative(a, along_x, dx) + upwind_derivative(b, along_z, dz));
        }
    }
    out
}

/// Explicit forces of the `acceleration` stage.
#[derive(Debug, Clone, Copy)]
pub struct Forces<'a> {
    /// Gravity (g_x, g_z) (m/s²).
    pub gravity: (f64, f64),
    /// The pressure pⁿ per cell (Pa), 0 on an open boundary.
    pub pressure: &'a [f64],
    /// ρ on the x faces (kg/m³).
    pub rho_u: &'a [f64],
    /// ρ on the z faces (kg/m³).
    pub rho_w: &'a [f64],
    /// An extra force per unit volume (N/m³) on the x and z faces (the grains' drag in
    /// CFD-DEM); `None` is 0.
    pub source: Option<(&'a [f64], &'a [f64])>,
    /// Faces closed by internal walls.
    pub blocked: Option<&'a Blocked>,
}

/// The `acceleration` stage: u* += Δt (g + f/ρ_f − ∇pⁿ/ρ_f) on every open face (walls and
/// blocked faces untouched). With pⁿ the discrete hydrostatic pressure of the current
/// density, g − ∇pⁿ/ρ_f is exactly 0: a fluid at rest stays at rest.
pub fn acceleration(grid: &Grid2, bc: &Boundaries, vel: &mut Velocity, dt: f64, f: &Forces) {
    let (nx, nz) = (grid.nx, grid.nz);
    let blocked_u = |face: usize| f.blocked.is_some_and(|b| b.u[face]);
    let blocked_w = |face: usize| f.blocked.is_some_and(|b| b.w[face]);
    for k in 0..nz {
        for i in 0..=nx {
            let face = grid.idx_at(Location::FaceX, i, k);
            if (!bc.periodic_x() && (i == 0 || i == nx)) || blocked_u(face) {
                continue;
            }
            let s = f.source.map_or(0.0, |(su, _)| su[face]);
            vel.u[face] += dt * (f.gravity.0 + s / f.rho_u[face]);
        }
    }
    let top = if bc.top == Boundary::Open { nz } else { nz - 1 };
    for k in 1..=top {
        for i in 0..nx {
            let face = grid.idx_at(Location::FaceZ, i, k);
            if blocked_w(face) {
                continue;
            }
            let s = f.source.map_or(0.0, |(_, sw)| sw[face]);
            vel.w[face] += dt * (f.gravity.1 + s / f.rho_w[face]);
        }
    }
    gradient_step(grid, bc, -dt, f.rho_u, f.rho_w, f.blocked, f.pressure, vel);
}

/// The advective CFL time step: Δt = cfl / (max|u|/dx + max|w|/dz), infinite at rest, NaN
/// if a velocity is NaN.
pub fn cfl_time_step(grid: &Grid2, vel: &Velocity, cfl: f64) -> f64 {
    let (um, wm) = vel.max_speeds();
    courant_step(grid, um, wm, cfl)
}

/// Δt = cfl / (um/dx + wm/dz) for the largest speeds |u| ≤ um, |w| ≤ wm (m/s) of the faces
/// that set the step: infinite at rest, NaN if a speed is NaN.
pub fn courant_step(grid: &Grid2, um: f64, wm: f64, cfl: f64) -> f64 {
    let rate = um / grid.dx + wm / grid.dz;
    if rate.is_nan() {
        f64::NAN
    } else if rate == 0.0 {
        f64::INFINITY
    } else {
        cfl / rate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn upwind_derivative_is_exact_on_lines_and_limited_at_jumps() {
        let line = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert!((upwind_derivative(2.0, line, 1.0) - 2.0).abs() < 1e-15);
        assert!((upwind_derivative(-2.0, line, 1.0) + 2.0).abs() < 1e-15);
        // A step: the upwind side sees no slope, the jump is taken first-order.
        let step = [0.0, 0.0, 0.0, 1.0, 1.0];
        assert_eq!(upwind_derivative(1.0, step, 1.0), 0.0);
        assert_eq!(upwind_derivative(-1.0, step, 1.0), -1.0);
    }

    #[test]
    fn uniform_flow_is_not_changed_and_cfl() {
        let g = Grid2::new(1.0, 0.5, 0.1);
        let bc = Boundaries::periodic_channel();
        let mut v = Velocity::zeros(&g);
        // u = 1 everywhere is not no-slip compatible at the walls, but away from them the
        // advection of a uniform field is 0.
        v.u.iter_mut().for_each(|u| *u = 1.0);
        let out = advection(&g, &bc, &v, 0.01);
        let mid = g.idx_at(Location::FaceX, 3, 2);
        assert_eq!(out.u[mid], 1.0);
        assert!((cfl_time_step(&g, &v, 0.5) - 0.05).abs() < 1e-15);
        assert_eq!(cfl_time_step(&g, &Velocity::zeros(&g), 0.5), f64::INFINITY);
    }
}
