//! The grain–fluid interface: the grain fraction c (c = 1 grains, c = 0 ambient fluid) per
//! cell, transported conservatively,
//!
//! ```text
//! ∂c/∂t + ∇·(c u) = c ∇·u    (= ∂c/∂t + u·∇c, since ∇·u = 0),
//! ```
//!
//! by direction splitting after Weymouth & Yue (J. Comput. Phys. 229, 2853–2865, 2010): one
//! sweep per direction, alternating the order from step to step, each
//!
//! ```text
//! c* = c − (q_{+½} − q_{−½}) + c_ind (ν_{+½} − ν_{−½}),   ν = u Δt/h,
//! ```
//!
//! with q the volume fraction carried through a face and c_ind = 1 if cⁿ > ½ else 0, fixed
//! for both sweeps. Summed over the sweeps the dilatation terms give c_ind Δt ∇·u, which the
//! projection makes 0: Σ c is conserved to the divergence residual, exactly through walls.
//!
//! The fluxes are THINC (Xiao, Honma & Kono, Int. J. Numer. Meth. Fluids 48, 1023–1040,
//! 2005): in the donor cell (local coordinate ξ ∈ [0, 1]) the fraction is the profile
//! H(ξ) = ½ (1 + α tanh(β (ξ − ξ0))), α = ±1 the direction in which c grows, β the
//! steepness and ξ0 fixed by ∫₀¹ H = c:
//!
//! ```text
//! tanh(β ξ0) = (cosh β − Q) / sinh β,   Q = exp(2 α β (c − ½)),
//! q = ∫_{1−ν}^{1} H dξ = ν/2 + α/(2β) [ln cosh(β (1 − ξ0)) − ln cosh(β (1 − ν − ξ0))].
//! ```
//!
//! Where c is nearly 0 or 1, or not monotone across the donor, the flux is upwind, q = ν c.
//!
//! An open top lets the ambient fluid through but carries no grains (q = 0 there): upwind
//! fluxes diffuse traces of c (10⁻¹⁰ and less) into the ambient fluid, and the air currents
//! over a coarse deposit can carry them up to the top; without this rule the small collapse
//! at 8 cells per L0 lost 2.4e-6 of its grain mass through the top.
use grainlab::fluid::{Boundaries, Velocity};
use grainlab::grid::{Grid2, Location};

/// Fractions closer than this to 0 or 1 are transported upwind.
const EPS: f64 = 1e-8;

/// Below this material fraction a cell holds no grains worth a packing (φ_p = 0).
const TRACE: f64 = 1e-12;

/// ln cosh x without overflow.
fn ln_cosh(x: f64) -> f64 {
    let a = x.abs();
    a + (-2.0 * a).exp().ln_1p() - std::f64::consts::LN_2
}

/// The fraction q of a cell volume that leaves the donor cell (fraction `c`, upstream
/// neighbour `up`, downstream neighbour `down`) through its downstream face when the face
/// Courant number is ν ∈ [0, 1].
pub fn thinc_outflow(up: f64, c: f64, down: f64, nu: f64, beta: f64) -> f64 {
    if nu <= 0.0 {
        return 0.0;
    }
    if !(EPS..=1.0 - EPS).contains(&c) || (down - c) * (c - up) <= 0.0 {
        return nu * c.clamp(0.0, 1.0);
    }
    let alpha = if down > up { 1.0 } else { -1.0 };
    let q = (2.0 * alpha * beta * (c - 0.5)).exp();
    let t = ((beta.cosh() - q) / beta.sinh()).clamp(-1.0 + 1e-15, 1.0 - 1e-15);
    let xi0 = t.atanh() / beta;
    let flux = 0.5 * nu
        + alpha / (2.0 * beta) * (ln_cosh(beta * (1.0 - xi0)) - ln_cosh(beta * (1.0 - nu - xi0)));
    // What the region can hold and what the cell has.
    flux.clamp((c - (1.0 - nu)).max(0.0), nu.min(c))
}

/// One direction of the split transport of `c` on rows (x sweep) or columns (z sweep).
#[allow(clippy::too_many_arguments)]
fn sweep(
    grid: &Grid2,
    bc: &Boundaries,
    c: &mut [f64],
    mut grains: Option<(&mut [f64], &GrainSplit)>,
    indicator: &[f64],
    vel: &Velocity,
    dt: f64,
    beta: f64,
    along_x: bool,
) {
    let (nx, nz) = (grid.nx, grid.nz);
    let (n_lines, n_cells, h) = if along_x {
        (nz, nx, grid.dx)
    } else {
        (nx, nz, grid.dz)
    };
    let periodic = along_x && bc.periodic_x();
    let mut line = vec![0.0; n_cells];
    let mut grain_line = vec![0.0; n_cells];
    let mut grain_flux = vec![0.0; n_cells + 1];
    let mut q = vec![0.0; n_cells + 1];
    let mut nu = vec![0.0; n_cells + 1];
    for l in 0..n_lines {
        let cell = |j: usize| {
            if along_x {
                grid.idx(j, l)
            } else {
                grid.idx(l, j)
            }
        };
        for (j, v) in line.iter_mut().enumerate() {
            *v = c[cell(j)];
        }
        // Neighbour j of the line, with ghosts: periodic wrap, else the boundary value
        // (walls), and 0 above an open top (what flows in is ambient fluid).
        let get = |j: isize| -> f64 {
            let n = n_cells as isize;
            if periodic {
                line[j.rem_euclid(n) as usize]
            } else if j < 0 {
                line[0]
            } else if j >= n {
                if !along_x && bc.top == grainlab::fluid::Boundary::Open {
                    0.0
                } else {
                    line[n_cells - 1]
                }
            } else {
                line[j as usize]
            }
        };
        for f in 0..=n_cells {
            let v = if along_x {
                vel.u[grid.idx_at(Location::FaceX, f, l)]
            } else {
                vel.w[grid.idx_at(Location::FaceZ, l, f)]
            };
            nu[f] = v * dt / h;
            let j = f as isize;
            q[f] = if nu[f] > 0.0 {
                thinc_outflow(get(j - 2), get(j - 1), get(j), nu[f], beta)
            } else if nu[f] < 0.0 {
                -thinc_outflow(get(j + 1), get(j), get(j - 1), -nu[f], beta)
            } else {
                0.0
            };
        }
        if !along_x && bc.top == grainlab::fluid::Boundary::Open {
            // The open top lets the ambient fluid through, never grains.
            q[n_cells] = 0.0;
        }
        if periodic {
            // Face n_cells is face 0.
            q[n_cells] = q[0];
            nu[n_cells] = nu[0];
        }
        for j in 0..n_cells {
            let k = cell(j);
            c[k] = line[j] - (q[j + 1] - q[j]) + indicator[k] * (nu[j + 1] - nu[j]);
        }
        if let Some((g, split)) = grains.as_mut() {
            // The grains go with the material at the packing φ_p = G/c of the donor cell.
            for (j, v) in grain_line.iter_mut().enumerate() {
                *v = g[cell(j)];
            }
            let packing = |j: usize| {
                if line[j] > TRACE {
                    (grain_line[j] / line[j]).min(1.0)
                } else {
                    0.0
                }
            };
            for f in 0..=n_cells {
                let donor = if q[f] > 0.0 {
                    f as isize - 1
                } else {
                    f as isize
                };
                let donor = if periodic {
                    donor.rem_euclid(n_cells as isize) as usize
                } else if donor < 0 || donor >= n_cells as isize {
                    grain_flux[f] = 0.0;
                    continue;
                } else {
                    donor as usize
                };
                grain_flux[f] = q[f] * packing(donor);
            }
            for j in 0..n_cells {
                let k = cell(j);
                let stretch = nu[j + 1] - nu[j] - 0.5 * split.dilatation[k];
                g[k] = grain_line[j] - (grain_flux[j + 1] - grain_flux[j])
                    + split.indicator[k] * stretch;
            }
        }
    }
}

/// Advances `c` by Δt with the divergence-free face velocity `vel`, x sweep first when
/// `x_first`. Each face Courant number |u| Δt / h must be ≤ 1 (the caller sub-steps).
pub fn advect(
    grid: &Grid2,
    bc: &Boundaries,
    c: &mut [f64],
    vel: &Velocity,
    dt: f64,
    beta: f64,
    x_first: bool,
) {
    advect_with_grains(grid, bc, c, None, vel, dt, beta, x_first);
}

/// The dilatation correction of the split transport of G (the grains' counterpart of
/// c_ind): G_ind = c_ind φ_p and the dilatation Δt ∇·u of each cell, fixed for both sweeps.
pub struct GrainSplit {
    indicator: Vec<f64>,
    dilatation: Vec<f64>,
}

/// [`advect`], and with `grains` the solid fraction G = c φ_p per cell carried with the
/// material (the two-fluid model, where `vel` is the grain velocity and need not be
/// divergence-free): through each face the volume q of material that [`advect`] moves, at the
/// packing φ_p = G/c of its donor cell, and in each sweep the correction
/// G_ind (Δν − Δt ∇·u/2), G_ind = c_ind φ_p: summed over the two sweeps it vanishes, so Σ G
/// is conserved exactly through walls and the open top (which lets no grains through), and a
/// full cell of uniform φ_p gets G − φ_p Δt ∇·u (Dφ/Dt = −φ ∇·u) without the splitting error
/// φ_p Δν_x Δν_z that the plain fluxes leave where the flow stretches the cell along one
/// direction and shortens it along the other.
#[allow(clippy::too_many_arguments)]
pub fn advect_with_grains(
    grid: &Grid2,
    bc: &Boundaries,
    c: &mut [f64],
    grains: Option<&mut [f64]>,
    vel: &Velocity,
    dt: f64,
    beta: f64,
    x_first: bool,
) {
    let indicator: Vec<f64> = c.iter().map(|&v| if v > 0.5 { 1.0 } else { 0.0 }).collect();
    let mut grains = grains.map(|g| {
        let split = GrainSplit {
            indicator: (0..g.len())
                .map(|j| {
                    let packing = if c[j] > TRACE {
                        (g[j] / c[j]).min(1.0)
                    } else {
                        0.0
                    };
                    indicator[j] * packing
                })
                .collect(),
            dilatation: (0..g.len())
                .map(|j| dt * vel.divergence(grid, j % grid.nx, j / grid.nx))
                .collect(),
        };
        (g, split)
    });
    for along_x in [x_first, !x_first] {
        sweep(
            grid,
            bc,
            c,
            grains.as_mut().map(|(g, s)| (&mut **g, &*s)),
            &indicator,
            vel,
            dt,
            beta,
            along_x,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use grainlab::fluid::Boundaries;

    #[test]
    fn thinc_flux_limits() {
        // A full or empty donor gives the upwind flux.
        assert_eq!(thinc_outflow(1.0, 1.0, 1.0, 0.3, 3.5), 0.3);
        assert_eq!(thinc_outflow(0.0, 0.0, 0.0, 0.3, 3.5), 0.0);
        // ν = 1 empties the cell entirely.
        let q = thinc_outflow(0.0, 0.4, 1.0, 1.0, 3.5);
        assert!((q - 0.4).abs() < 1e-12, "{q}");
        // The front of a filling profile (grains downstream) leaves more than the back.
        let rising = thinc_outflow(0.0, 0.5, 1.0, 0.2, 3.5);
        let falling = thinc_outflow(1.0, 0.5, 0.0, 0.2, 3.5);
        assert!(rising > 0.1 && falling < 0.1 && (rising + falling - 0.2).abs() < 1e-12);
    }

    #[test]
    fn a_square_carried_by_uniform_flow_keeps_its_mass_and_bounds() {
        let g = Grid2::new(1.0, 1.0, 1.0 / 40.0);
        let bc = Boundaries::closed_box();
        let mut c = vec![0.0; g.len()];
        for k in 10..20 {
            for i in 10..20 {
                c[g.idx(i, k)] = 1.0;
            }
        }
        let mass: f64 = c.iter().sum();
        // Uniform diagonal flow inside the box (walls far away from the square).
        let mut v = Velocity::zeros(&g);
        for k in 0..g.nz {
            for i in 1..g.nx {
                v.u[g.idx_at(Location::FaceX, i, k)] = 1.0;
            }
        }
        for k in 1..g.nz {
            for i in 0..g.nx {
                v.w[g.idx_at(Location::FaceZ, i, k)] = 0.5;
            }
        }
        let dt = 0.3 * g.dx;
        for s in 0..40 {
            advect(&g, &bc, &mut c, &v, dt, 3.5, s % 2 == 0);
        }
        let after: f64 = c.iter().sum();
        assert!((after - mass).abs() < 1e-10 * mass, "{mass} → {after}");
        let (lo, hi) = c
            .iter()
            .fold((1.0_f64, 0.0_f64), |(a, b), &x| (a.min(x), b.max(x)));
        assert!(lo > -1e-6 && hi < 1.0 + 1e-6, "bounds {lo} {hi}");
        // Still sharp: most of the mass in nearly full cells.
        let full: f64 = c.iter().filter(|&&x| x > 0.9).sum();
        assert!(full > 0.7 * mass, "{full} of {mass}");
    }
}
