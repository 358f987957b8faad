//! Grains as a structure of arrays.
use crate::contact::{Body, V3};
use grainlab::io::Checkpoint;
use grainlab::Result;

/// Moment of inertia factor of a solid sphere, I = 2/5 m r².
pub const INERTIA: f64 = 0.4;

/// The grains: positions, velocities, angular velocities, forces, torques, radii, masses.
#[derive(Debug, Clone, Default)]
pub struct Particles {
    /// Positions (m).
    pub x: Vec<V3>,
    /// Velocities (m/s).
    pub v: Vec<V3>,
    /// Angular velocities (rad/s).
    pub w: Vec<V3>,
    /// Forces (N), filled by the force stage.
    pub f: Vec<V3>,
    /// Torques (N m), filled by the force stage.
    pub t: Vec<V3>,
    /// Radii (m).
    pub r: Vec<f64>,
    /// Masses (kg).
    pub m: Vec<f64>,
    /// Each grain's number: its index in the packing it started from (the order of the
    /// output's particle columns), kept through the reorderings in memory of
    /// [`System`](crate::system::System) (`dem.sort_every`).
    pub id: Vec<u32>,
}

impl Particles {
    /// Grains of density `rho` at rest at `x` with radii `r`.
    pub fn new(x: Vec<V3>, r: Vec<f64>, rho: f64) -> Particles {
        let n = x.len();
        let m = r
            .iter()
            .map(|r| rho * 4.0 / 3.0 * std::f64::consts::PI * r * r * r)
            .collect();
        Particles {
            x,
            v: vec![V3::zeros(); n],
            w: vec![V3::zeros(); n],
            f: vec![V3::zeros(); n],
            t: vec![V3::zeros(); n],
            r,
            m,
            id: (0..n as u32).collect(),
        }
    }
    /// Number of grains.
    pub fn len(&self) -> usize {
        self.x.len()
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    /// Kinematic state of grain i.
    #[inline]
    pub fn body(&self, i: usize) -> Body {
        Body {
            v: self.v[i],
            w: self.w[i],
            r: self.r[i],
            m: self.m[i],
        }
    }
    /// Volume of grain i (m³).
    pub fn volume(&self, i: usize) -> f64 {
        4.0 / 3.0 * std::f64::consts::PI * self.r[i].powi(3)
    }
    /// Keep only the grains for which `keep` is true (order preserved).
    pub fn retain(&mut self, keep: &[bool]) {
        fn filt<T: Copy>(v: &mut Vec<T>, keep: &[bool]) {
            let mut k = keep.iter();
            v.retain(|_| *k.next().unwrap_or(&false));
        }
        filt(&mut self.x, keep);
        filt(&mut self.v, keep);
        filt(&mut self.w, keep);
        filt(&mut self.f, keep);
        filt(&mut self.t, keep);
        filt(&mut self.r, keep);
        filt(&mut self.m, keep);
        filt(&mut self.id, keep);
    }
    /// Reorder the grains by `order` (a permutation).
    pub fn permute(&mut self, order: &[usize]) {
        fn perm<T: Copy>(v: &mut Vec<T>, order: &[usize]) {
            *v = order.iter().map(|&i| v[i]).collect();
        }
        perm(&mut self.x, order);
        perm(&mut self.v, order);
        perm(&mut self.w, order);
        perm(&mut self.f, order);
        perm(&mut self.t, order);
        perm(&mut self.r, order);
        perm(&mut self.m, order);
        perm(&mut self.id, order);
    }

    /// Number the grains in their present order (the order of a packing being written).
    pub fn number_in_order(&mut self) {
        self.id = (0..self.len() as u32).collect();
    }

    /// Whether the grains are in the order of their numbers ([`Particles::id`]).
    pub fn in_order(&self) -> bool {
        self.id.iter().enumerate().all(|(k, &i)| i as usize == k)
    }

    /// The grains in the order of their numbers (a copy), or None if they are in it.
    pub fn numbered(&self) -> Option<Particles> {
        if self.in_order() {
            return None;
        }
        let mut order = vec![0; self.len()];
        for (k, &i) in self.id.iter().enumerate() {
            order[i as usize] = k;
        }
        let mut p = self.clone();
        p.permute(&order);
        Some(p)
    }
    /// Translational plus rotational kinetic energy Σ ½ m v² + ½ I ω² (J).
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.len())
            .map(|i| {
                let m = self.m[i];
                0.5 * m * self.v[i].norm_squared()
                    + 0.5 * INERTIA * m * self.r[i] * self.r[i] * self.w[i].norm_squared()
            })
            .sum()
    }
    /// Gravitational potential energy Σ m g z (J), g along −z.
    pub fn potential_energy(&self, g: f64) -> f64 {
        (0..self.len()).map(|i| self.m[i] * g * self.x[i].z).sum()
    }
    /// Total linear momentum (kg m/s).
    pub fn momentum(&self) -> V3 {
        (0..self.len()).fold(V3::zeros(), |a, i| a + self.v[i] * self.m[i])
    }
}

/// Vectors as a flat array x0, y0, z0, x1, … (for a checkpoint).
pub fn flatten(v: &[V3]) -> Vec<f64> {
    v.iter().flat_map(|a| [a.x, a.y, a.z]).collect()
}

/// The inverse of [`flatten`] (a trailing partial vector is dropped).
pub fn unflatten(v: &[f64]) -> Vec<V3> {
    v.chunks_exact(3)
        .map(|c| V3::new(c[0], c[1], c[2]))
        .collect()
}

impl Particles {
    /// Stores every per-grain array (the forces and torques too: velocity Verlet starts a
    /// step from them) in `ck`, under `prefix`.
    pub fn save(&self, ck: &mut Checkpoint, prefix: &str) {
        for (name, v) in [
            ("x", &self.x),
            ("v", &self.v),
            ("w", &self.w),
            ("f", &self.f),
            ("t", &self.t),
        ] {
            ck.put_f64s(&format!("{prefix}{name}"), flatten(v));
        }
        ck.put_f64s(&format!("{prefix}r"), self.r.clone());
        ck.put_f64s(&format!("{prefix}m"), self.m.clone());
        // Only if reordered: grains in order are restored so without it.
        if !self.in_order() {
            ck.put_u64s(
                &format!("{prefix}id"),
                self.id.iter().map(|&i| i as u64).collect(),
            );
        }
    }

    /// The grains [`Particles::save`] stored under `prefix`.
    pub fn restore(ck: &Checkpoint, prefix: &str) -> Result<Particles> {
        let r = ck.f64s(&format!("{prefix}r"))?.to_vec();
        let n = r.len();
        let vectors = |name: &str| -> Result<Vec<V3>> {
            Ok(unflatten(
                ck.f64s_of_len(&format!("{prefix}{name}"), 3 * n)?,
            ))
        };
        // A checkpoint without the numbers (written before grains were reordered) is in order.
        let name = format!("{prefix}id");
        let id = if ck.has(&name) {
            let ids = ck.u64s(&name)?;
            let mut seen = vec![false; n];
            for &i in ids {
                match seen.get_mut(i as usize) {
                    Some(s) if !*s => *s = true,
                    _ => break,
                }
            }
            if ids.len() != n || seen.contains(&false) {
                return Err(ck.wrong(&name, &format!("a numbering of the {n} grains")));
            }
            ids.iter().map(|&i| i as u32).collect()
        } else {
            (0..n as u32).collect()
        };
        Ok(Particles {
            id,
            x: vectors("x")?,
            v: vectors("v")?,
            w: vectors("w")?,
            f: vectors("f")?,
            t: vectors("t")?,
            m: ck.f64s_of_len(&format!("{prefix}m"), n)?.to_vec(),
            r,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reordered grains come back with their numbers; grains in order store none and come
    /// back numbered in order; a numbering that repeats a grain is refused by its entry.
    #[test]
    fn a_checkpoint_keeps_the_numbers_of_reordered_grains_and_refuses_a_bad_numbering() {
        let x: Vec<V3> = (0..4).map(|k| V3::new(k as f64, 0.0, 0.0)).collect();
        let mut p = Particles::new(x.clone(), vec![1e-3; 4], 2500.0);
        let mut ck = Checkpoint::new();
        p.save(&mut ck, "p_");
        assert!(!ck.has("p_id"));
        assert_eq!(Particles::restore(&ck, "p_").unwrap().id, vec![0, 1, 2, 3]);
        p.permute(&[2, 0, 3, 1]);
        p.save(&mut ck, "p_");
        let back = Particles::restore(&ck, "p_").unwrap();
        assert_eq!(back.id, vec![2, 0, 3, 1]);
        assert_eq!(back.numbered().unwrap().x, x);
        ck.put_u64s("p_id", vec![2, 0, 2, 1]);
        let e = Particles::restore(&ck, "p_").unwrap_err().to_string();
        assert!(
            e.contains("p_id") && e.contains("numbering of the 4 grains"),
            "{e}"
        );
    }
}
