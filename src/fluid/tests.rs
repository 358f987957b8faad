//! Convergence ladders of the MAC solver against exact Newtonian solutions, and the
//! properties the rest of grainlab relies on (symmetry, rest, divergence).
use super::multigrid::Multigrid;
use super::*;
use crate::grid::{Grid2, Location};

/// Largest |u_face − exact(z)| over the x faces, relative to max |exact|.
fn relative_error(g: &Grid2, v: &Velocity, exact: impl Fn(f64) -> f64) -> f64 {
    let mut err = 0.0_f64;
    let mut scale = 0.0_f64;
    for k in 0..g.nz {
        let e = exact(g.zc(k));
        scale = scale.max(e.abs());
        for i in 0..=g.nx {
            err = err.max((v.u[g.idx_at(Location::FaceX, i, k)] - e).abs());
        }
    }
    err / scale
}

/// Asserts a ladder of errors (each resolution twice the previous) ends below 1e-3 with
/// every measured order log2(e_n / e_2n) in [1.8, 2.2].
fn assert_second_order(name: &str, errors: &[f64]) {
    let orders: Vec<f64> = errors.windows(2).map(|e| (e[0] / e[1]).log2()).collect();
    eprintln!("{name} errors {errors:?}, orders {orders:.3?}");
    assert!(errors[errors.len() - 1] < 1e-3, "{name}: {errors:?}");
    for o in orders {
        assert!(
            (1.8..2.2).contains(&o),
            "{name}: order {o}, errors {errors:?}"
        );
    }
}

fn steady(fluid: &mut Fluid, props: &Properties, dt: f64, steps: usize) {
    let params = StepParams {
        dt,
        viscous: SolverParams::default(),
        projection: SolverParams::default(),
        advect: true,
    };
    for _ in 0..steps {
        fluid.step(&params, props).unwrap();
    }
}

/// Uniform density and viscosity (cells, cells, corners) on `g`.
fn uniform(g: &Grid2, rho: f64, eta: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    (
        vec![rho; g.len()],
        vec![eta; g.len()],
        vec![eta; (g.nx + 1) * (g.nz + 1)],
    )
}

/// Plane Poiseuille flow driven by a body force G along x between no-slip walls at z = 0 and
/// z = H, periodic in x: u(z) = ρ G z (H − z) / (2η).
fn poiseuille_error(nz: usize) -> f64 {
    let (h, eta, rho, gx) = (1.0, 0.5, 2.0, 3.0);
    let g = Grid2 {
        nx: 4,
        nz,
        dx: 0.25,
        dz: h / nz as f64,
    };
    let bc = Boundaries::periodic_channel();
    let mut fluid = Fluid::new(&g, &bc).unwrap();
    let (rho_c, eta_c, eta_n) = uniform(&g, rho, eta);
    let slip = Slip::no_slip(&g);
    let props = Properties::new(&rho_c, &eta_c, &eta_n, &slip, (gx, 0.0));
    // Implicit Euler with Δt = 50 viscous times: each step divides the transient by ~ 500.
    steady(&mut fluid, &props, 50.0 * rho * h * h / eta, 6);
    relative_error(&g, &fluid.vel, |z| rho * gx * z * (h - z) / (2.0 * eta))
}

#[test]
fn poiseuille_converges_at_second_order() {
    assert_second_order("Poiseuille", &[8, 16, 32, 64].map(poiseuille_error));
}

/// Couette flow with a viscosity growing with height, η(z) = η0 (1 + a z/H), floor at rest,
/// top wall at U: the shear stress τ is uniform, so u(z) = (τ H / (a η0)) ln(1 + a z/H) with
/// τ = a η0 U / (H ln(1 + a)). Constant viscosity would be reproduced exactly by the
/// stencil; this one is not, and measures the variable-viscosity discretisation.
fn couette_error(nz: usize) -> f64 {
    let (h, eta0, a, u_top, rho) = (0.5, 1e-2, 4.0, 0.3, 1.0);
    let g = Grid2 {
        nx: 3,
        nz,
        dx: 0.1,
        dz: h / nz as f64,
    };
    let mut bc = Boundaries::periodic_channel();
    bc.top = Boundary::Wall { velocity: u_top };
    let mut fluid = Fluid::new(&g, &bc).unwrap();
    let eta = |z: f64| eta0 * (1.0 + a * z / h);
    let rho_c = vec![rho; g.len()];
    let eta_c: Vec<f64> = (0..g.len()).map(|c| eta(g.zc(c / g.nx))).collect();
    let eta_n: Vec<f64> = (0..(g.nx + 1) * (g.nz + 1))
        .map(|n| eta((n / (g.nx + 1)) as f64 * g.dz))
        .collect();
    let slip = Slip::no_slip(&g);
    let props = Properties::new(&rho_c, &eta_c, &eta_n, &slip, (0.0, -9.81));
    steady(&mut fluid, &props, 50.0 * rho * h * h / eta0, 6);
    let tau = a * eta0 * u_top / (h * (1.0 + a).ln());
    relative_error(&g, &fluid.vel, |z| {
        tau * h / (a * eta0) * (1.0 + a * z / h).ln()
    })
}

/// Brinkman flow: the Poiseuille channel with an implicit linear drag K on every face,
/// η u'' − K u + ρ G = 0, u(0) = u(H) = 0, whose solution is
/// u(z) = (ρG/K) [1 − cosh(λ(z − H/2)) / cosh(λH/2)], λ = √(K/η).
fn brinkman_error(nz: usize) -> f64 {
    let (h, eta, rho, gx, k_drag) = (1.0, 0.5, 2.0, 3.0, 8.0);
    let g = Grid2 {
        nx: 4,
        nz,
        dx: 0.25,
        dz: h / nz as f64,
    };
    let bc = Boundaries::periodic_channel();
    let mut fluid = Fluid::new(&g, &bc).unwrap();
    let (rho_c, eta_c, eta_n) = uniform(&g, rho, eta);
    let slip = Slip::no_slip(&g);
    let (ku, kw) = (
        vec![k_drag; g.len_at(Location::FaceX)],
        vec![k_drag; g.len_at(Location::FaceZ)],
    );
    let props = Properties {
        drag: Some((&ku, &kw)),
        partner: None,
        ..Properties::new(&rho_c, &eta_c, &eta_n, &slip, (gx, 0.0))
    };
    steady(&mut fluid, &props, 50.0 * rho * h * h / eta, 6);
    let lambda = (k_drag / eta).sqrt();
    relative_error(&g, &fluid.vel, |z| {
        rho * gx / k_drag * (1.0 - (lambda * (z - 0.5 * h)).cosh() / (0.5 * lambda * h).cosh())
    })
}

#[test]
fn brinkman_flow_with_implicit_drag_converges_at_second_order() {
    assert_second_order("Brinkman", &[16, 32, 64, 128].map(brinkman_error));
}

#[test]
fn a_stiff_implicit_drag_relaxes_without_overshoot() {
    // Uniform flow in a periodic box with free-slip walls, no body force, K Δt/ρ = 1000:
    // backward Euler gives u_n = u_0 / (1 + K Δt/ρ)^n exactly (explicit drag would give
    // (1 − 1000)^n and blow up).
    let g = Grid2 {
        nx: 4,
        nz: 3,
        dx: 0.1,
        dz: 0.1,
    };
    let bc = Boundaries::periodic_channel();
    let mut fluid = Fluid::new(&g, &bc).unwrap();
    fluid.vel.u.iter_mut().for_each(|u| *u = 0.2);
    let (rho, k_drag, dt) = (1000.0, 1e6, 1.0);
    let (rho_c, eta_c, eta_n) = uniform(&g, rho, 1e-3);
    let slip = Slip::uniform(&g, 0.0);
    let (ku, kw) = (
        vec![k_drag; g.len_at(Location::FaceX)],
        vec![k_drag; g.len_at(Location::FaceZ)],
    );
    let props = Properties {
        drag: Some((&ku, &kw)),
        partner: None,
        ..Properties::new(&rho_c, &eta_c, &eta_n, &slip, (0.0, 0.0))
    };
    steady(&mut fluid, &props, dt, 2);
    let want = 0.2 / (1.0 + k_drag * dt / rho).powi(2);
    for &u in &fluid.vel.u {
        assert!((u - want).abs() < 1e-9 * want, "{u} vs {want}");
    }
}

#[test]
fn variable_viscosity_couette_converges_at_second_order() {
    assert_second_order("Couette", &[16, 32, 64, 128].map(couette_error));
}

#[test]
fn uniform_viscosity_couette_is_exact() {
    // The linear profile is reproduced to rounding by the stencil and the wall ghosts.
    let g = Grid2 {
        nx: 2,
        nz: 7,
        dx: 0.1,
        dz: 0.1,
    };
    let mut bc = Boundaries::periodic_channel();
    bc.top = Boundary::Wall { velocity: 1.0 };
    let mut fluid = Fluid::new(&g, &bc).unwrap();
    let ones = vec![1.0; g.len()];
    let eta_n = vec![1.0; (g.nx + 1) * (g.nz + 1)];
    let slip = Slip::no_slip(&g);
    let props = Properties::new(&ones, &ones, &eta_n, &slip, (0.0, 0.0));
    steady(&mut fluid, &props, 1e6, 3);
    let err = relative_error(&g, &fluid.vel, |z| z / 0.7);
    assert!(err < 1e-10, "{err}");
}

#[test]
fn viscous_matrix_is_symmetric_with_varying_viscosity_and_slip() {
    let lid = Boundaries {
        top: Boundary::Wall { velocity: 0.3 },
        ..Boundaries::closed_box()
    };
    for bc in [Boundaries::open_box(), Boundaries::periodic_channel(), lid] {
        let g = Grid2 {
            nx: 5,
            nz: 4,
            dx: 0.2,
            dz: 0.1,
        };
        let v = Viscous::new(&g, &bc).unwrap();
        let eta_c: Vec<f64> = (0..g.len())
            .map(|c| 1.0 + (c as f64 * 1.7).sin().abs() * 1e3)
            .collect();
        let eta_n = corner_viscosity_harmonic(&g, &bc, &eta_c);
        let rho_u = vec![2.0; g.len_at(Location::FaceX)];
        let rho_w = vec![3.0; g.len_at(Location::FaceZ)];
        let mut slip = Slip::uniform(&g, 5.0);
        slip.bottom[2] = 0.0;
        let mut blocked = Blocked::gate(&g, 2);
        blocked.w[g.idx_at(Location::FaceZ, 1, 2)] = true;
        let input = ViscousInput {
            eta_centre: &eta_c,
            eta_corner: &eta_n,
            rho_u: &rho_u,
            rho_w: &rho_w,
            slip: &slip,
            blocked: Some(&blocked),
        };
        let mut v = v;
        let full = v.full_matrix(0.01, &input);
        // The values-only assembly gives the stencil's lower triangle, bit for bit, with and
        // without blocked faces.
        for blocked in [None, Some(&blocked)] {
            let input = ViscousInput { blocked, ..input };
            let lower: Vec<_> = v
                .full_matrix(0.01, &input)
                .into_iter()
                .filter(|&(r, c, _)| c <= r)
                .map(|(r, c, x)| (r, c, x.to_bits()))
                .collect();
            let assembled: Vec<_> = v
                .assembled(0.01, &input)
                .into_iter()
                .map(|(r, c, x)| (r, c, x.to_bits()))
                .collect();
            assert_eq!(assembled, lower, "{bc:?}, blocked {}", blocked.is_some());
        }
        let mut dense = vec![vec![0.0; v.unknowns()]; v.unknowns()];
        for (r, c, x) in full {
            dense[r][c] += x;
        }
        for (r, row) in dense.iter().enumerate() {
            for (c, &a) in row.iter().enumerate().take(r) {
                let b = dense[c][r];
                assert!(
                    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()),
                    "A[{r}][{c}] = {a}, A[{c}][{r}] = {b}"
                );
            }
        }
    }
}

/// Multigrid's finest level, filled in place by the viscous assembly, holds the values the
/// scatter of the lower-triangle entries gives (A x the same bits), with and without
/// blocked faces.
#[test]
fn the_viscous_values_in_place_are_those_of_the_entries() {
    let g = Grid2 {
        nx: 24,
        nz: 24,
        dx: 0.01,
        dz: 0.02,
    };
    let bc = Boundaries::open_box();
    let mut v = Viscous::with_method(&g, &bc, SolverMethod::Multigrid).unwrap();
    let n = v.unknowns();
    let eta_c: Vec<f64> = (0..g.len())
        .map(|c| 1e-3 + (c as f64 * 0.37).sin().abs() * 1e4)
        .collect();
    let eta_n = corner_viscosity_harmonic(&g, &bc, &eta_c);
    let rho_u = vec![1.5e3; g.len_at(Location::FaceX)];
    let rho_w = vec![1.2; g.len_at(Location::FaceZ)];
    let slip = Slip::uniform(&g, 50.0);
    let gate = Blocked::gate(&g, 7);
    let x: Vec<f64> = (0..n).map(|j| (j as f64 * 0.71).cos()).collect();
    let positions: Vec<_> = (0..n).map(|id| v.position(id)).collect();
    for blocked in [None, Some(&gate)] {
        let input = ViscousInput {
            eta_centre: &eta_c,
            eta_corner: &eta_n,
            rho_u: &rho_u,
            rho_w: &rho_w,
            slip: &slip,
            blocked,
        };
        let lower: Vec<_> = v
            .full_matrix(1e-3, &input)
            .into_iter()
            .filter(|&(r, c, _)| c <= r)
            .collect();
        let entries: Vec<_> = lower.iter().map(|&(r, c, _)| (r, c)).collect();
        let values: Vec<_> = lower.iter().map(|&(_, _, a)| a).collect();
        let mut reference = Multigrid::new("reference", n, &entries, &positions, 1.3).unwrap();
        reference.factor(&values).unwrap();
        let mut want = vec![0.0; n];
        reference.apply(&x, &mut want);
        let got = v
            .applied(1e-3, &input, &x)
            .expect("multigrid fills in place");
        let bits = |y: &[f64]| y.iter().map(|a| a.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&got), bits(&want), "blocked {}", blocked.is_some());
    }
}

/// Two fluids of densities 1 and 2000 side by side behind a gate (the column of a collapse),
/// open above: with the hydrostatic pressure they stay at rest to rounding.
#[test]
fn heavy_column_behind_a_gate_stays_at_rest() {
    let g = Grid2 {
        nx: 8,
        nz: 6,
        dx: 0.01,
        dz: 0.01,
    };
    let bc = Boundaries::open_box();
    let mut fluid = Fluid::new(&g, &bc).unwrap();
    let rho: Vec<f64> = (0..g.len())
        .map(|c| {
            if c % g.nx < 3 && c / g.nx < 4 {
                2000.0
            } else {
                1.0
            }
        })
        .collect();
    let eta: Vec<f64> = rho
        .iter()
        .map(|&r| if r > 1.0 { 10.0 } else { 1e-5 })
        .collect();
    let eta_n = corner_viscosity_harmonic(&g, &bc, &eta);
    let slip = Slip::no_slip(&g);
    let gate = Blocked::gate(&g, 3);
    let props = Properties {
        blocked: Some(&gate),
        ..Properties::new(&rho, &eta, &eta_n, &slip, (0.0, -9.81))
    };
    fluid
        .hydrostatic_pressure(&props, &SolverParams::default())
        .unwrap();
    // Bottom cell of the column: ρ g (H − z) with H = 4 dz, z = dz/2, plus the 2 air cells.
    let p0 = fluid.p[g.idx(0, 0)];
    let expect = 9.81 * (2000.0 * 3.5 * 0.01 + 1.0 * 2.0 * 0.01);
    assert!((p0 - expect).abs() < 1e-9 * expect, "{p0} vs {expect}");
    steady(&mut fluid, &props, 1e-3, 20);
    let (um, wm) = fluid.vel.max_speeds();
    assert!(um.max(wm) < 1e-12, "spurious speed {um:e}, {wm:e}");
}

/// The projection of a fixed wavy velocity on a 6 × 5 open box with variable face densities
/// and a divergence target, with `partner` (its face fields drawn from `partner_seed`).
fn project(partner_seed: Option<f64>) -> (Velocity, Vec<f64>, ProjectionInfo, Vec<f64>, Grid2) {
    let g = Grid2 {
        nx: 6,
        nz: 5,
        dx: 0.1,
        dz: 0.1,
    };
    let bc = Boundaries::open_box();
    let mut proj = Projection::new(&g, &bc).unwrap();
    let mut v = Velocity::zeros(&g);
    for (j, u) in v.u.iter_mut().enumerate() {
        *u = (j as f64 * 0.37).sin();
    }
    for (j, w) in v.w.iter_mut().enumerate() {
        *w = (j as f64 * 0.71).cos();
    }
    // Walls stay walls.
    for k in 0..g.nz {
        v.u[g.idx_at(Location::FaceX, 0, k)] = 0.0;
        v.u[g.idx_at(Location::FaceX, g.nx, k)] = 0.0;
    }
    for i in 0..g.nx {
        v.w[g.idx_at(Location::FaceZ, i, 0)] = 0.0;
    }
    let rho_u: Vec<f64> = (0..g.len_at(Location::FaceX))
        .map(|j| 1.0 + j as f64)
        .collect();
    let rho_w = vec![7.0; g.len_at(Location::FaceZ)];
    let target: Vec<f64> = (0..g.len()).map(|c| 0.1 * c as f64).collect();
    let mut dp = vec![0.0; g.len()];
    let field = |n: usize, a: f64| -> Vec<f64> {
        (0..n)
            .map(|j| a * (1.0 + (j as f64 * 1.3).sin().abs()))
            .collect()
    };
    let (nu, nw) = (g.len_at(Location::FaceX), g.len_at(Location::FaceZ));
    let fields = partner_seed.map(|a| {
        [
            field(nu, a),
            field(nw, a),
            field(nu, 25.0 * a),
            field(nw, 25.0 * a),
        ]
    });
    let partner = fields.as_ref().map(|[mu, mw, eu, ew]| Partner {
        mobility: (mu, mw),
        entrained: (eu, ew),
    });
    let info = proj
        .solve(
            &ProjectionParams {
                dt: 0.01,
                solver: SolverParams::default(),
            },
            &ProjectionInput {
                rho_u: &rho_u,
                rho_w: &rho_w,
                target: Some(&target),
                blocked: None,
                partner,
            },
            &mut v,
            &mut dp,
        )
        .unwrap();
    (v, dp, info, target, g)
}

#[test]
fn projection_meets_a_divergence_target() {
    let (_, dp, info, _, _) = project(None);
    assert!(info.max_divergence_error < 1e-10, "{info:?}");
    assert!(dp.iter().any(|&p| p != 0.0));
}

/// With a partner phase the mixture meets the target (the residual check measures the fluid's
/// flux plus the partner's answer), the fluid alone does not: it answers only its share; and
/// the larger conductance gives a smaller pressure increment.
#[test]
fn the_mixture_projection_meets_the_mixture_target() {
    let (v0, dp0, _, target, g) = project(None);
    let (v, dp, info) = {
        let (v, dp, info, _, _) = project(Some(0.02));
        (v, dp, info)
    };
    assert!(info.max_divergence_error < 1e-10, "{info:?}");
    let own = (0..g.nz)
        .flat_map(|k| (0..g.nx).map(move |i| (i, k)))
        .map(|(i, k)| (v.divergence(&g, i, k) - target[g.idx(i, k)]).abs())
        .fold(0.0, f64::max);
    assert!(own > 1e-3, "the fluid alone met the target: {own}");
    let norm = |p: &[f64]| p.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(norm(&dp) < norm(&dp0), "{} vs {}", norm(&dp), norm(&dp0));
    assert_ne!(v.u, v0.u);
    // A partner that does not answer (M = E = 0) changes nothing, bit for bit.
    let (vz, dpz, _, _, _) = project(Some(0.0));
    assert_eq!(dpz, dp0);
    assert_eq!(vz.u, v0.u);
    assert_eq!(vz.w, v0.w);
}
