//! The L1-medial skeleton (Huang, Wu, Cohen-Or, Gong, Zhang, Li & Chen, SIGGRAPH 2013).
//!
//! Sample points X are iteratively moved to the weighted L1-median of the input points Q in a
//! neighbourhood of support `h`, plus a repulsion from the other samples that is weighted by the
//! sample's directionality σ (so samples spread along a branch instead of clumping):
//!
//! x_i ← Σ_j q_j α_ij / Σ_j α_ij + μ σ_i Σ_i' (x_i − x_i') β_ii' / Σ_i' β_ii',
//! α_ij = θ(|x_i − q_j|) / |x_i − q_j| / d_j,   β_ii' = θ(|x_i − x_i'|) / |x_i − x_i'|²,
//! θ(r) = exp(−r² / (h/2)²), d_j the local density of q_j, σ_i = λ1 / (λ1 + λ2 + λ3) of the
//! θ-weighted covariance of the samples around x_i.
//!
//! The support grows in stages (h, h + Δh, ...). Optionally each input point carries a direction and
//! α is further weighted by how parallel it is to the sample's own direction: that keeps two
//! skeletons of crossing cables from being pulled into one (our extension; the paper leaves the
//! separation of touching or crossing cables open).

use super::geom::*;
use crate::cloud::SpatialIndex;
use crate::deadline::Deadline;
use rayon::prelude::*;

#[derive(Debug, Clone, Copy)]
pub struct L1Options {
    /// Initial support radius h.
    pub h: f64,
    /// Support growth per stage (Δh, absolute).
    pub dh: f64,
    pub stages: usize,
    pub iterations: usize,
    /// Repulsion weight μ ∈ [0, 0.5).
    pub mu: f64,
}

/// The contracted samples with their directionality and principal direction.
#[derive(Debug, Clone, Default)]
pub struct L1Skeleton {
    pub points: Vec<V3>,
    pub sigma: Vec<f64>,
    pub dirs: Vec<V3>,
}

#[inline]
fn theta(r2: f64, h: f64) -> f64 {
    (-r2 / (0.25 * h * h)).exp()
}

/// Runs the contraction. `q_dirs`, when given, holds a unit direction per input point. Stops
/// iterating once `deadline` has passed (the caller checks it).
pub fn l1_medial(
    q: &[V3],
    q_dirs: Option<&[V3]>,
    x0: Vec<V3>,
    opts: &L1Options,
    deadline: &Deadline,
) -> L1Skeleton {
    if q.is_empty() || x0.is_empty() || opts.h.is_nan() || opts.h <= 0.0 {
        return L1Skeleton::default();
    }
    l1_medial_indexed(q, &SpatialIndex::new(q), q_dirs, x0, opts, deadline)
}

/// [`l1_medial`] with the caller's index of `q` (built by `SpatialIndex::new(q)`), so one index
/// serves the caller's other queries too.
pub fn l1_medial_indexed(
    q: &[V3],
    q_index: &SpatialIndex,
    q_dirs: Option<&[V3]>,
    x0: Vec<V3>,
    opts: &L1Options,
    deadline: &Deadline,
) -> L1Skeleton {
    if q.is_empty() || x0.is_empty() || opts.h.is_nan() || opts.h <= 0.0 {
        return L1Skeleton::default();
    }
    // Density weights (the paper's 1/d_j, so dense and sparse parts pull alike).
    let inv_density: Vec<f64> = q
        .par_iter()
        .map(|p| {
            let nb = q_index.within(p, opts.h);
            let d: f64 = nb.iter().map(|&j| theta(dist2(*p, q[j]), opts.h)).sum();
            1.0 / d.max(1.0)
        })
        .collect();
    let mut x = x0;
    // Initial directions: from the nearest input point's direction, or none.
    let mut dirs: Vec<V3> = match q_dirs {
        Some(qd) => x
            .iter()
            .map(|p| {
                q_index
                    .nearest_one(p)
                    .map(|(j, _)| qd[j])
                    .unwrap_or([1.0, 0.0, 0.0])
            })
            .collect(),
        None => vec![[0.0; 3]; x.len()],
    };
    let mut sigma = vec![0.0; x.len()];
    let mut h = opts.h;
    for _stage in 0..opts.stages.max(1) {
        for _it in 0..opts.iterations.max(1) {
            if deadline.expired() {
                break;
            }
            let x_index = SpatialIndex::new(&x);
            let new: Vec<(V3, V3, f64)> = x
                .par_iter()
                .enumerate()
                .map(|(i, p)| {
                    let xi = *p;
                    // Directionality and repulsion from the same sample neighbourhood.
                    let xn = x_index.within(&xi, h);
                    let mut c = Cov::default();
                    let mut rep = [0.0; 3];
                    let mut bd = 0.0;
                    for &k in &xn {
                        let w = sub(xi, x[k]);
                        let r2 = dot(w, w);
                        let th = theta(r2, h);
                        c.add(x[k], th);
                        if k != i {
                            let floor = 1e-12 * h * h;
                            let (r2, th) = if r2 < floor {
                                (floor, theta(floor, h))
                            } else {
                                (r2, th)
                            };
                            let b = th / r2;
                            rep = add(rep, scale(w, b));
                            bd += b;
                        }
                    }
                    let (s, pdir) = if xn.len() < 3 {
                        (0.0, dirs[i])
                    } else {
                        let (vals, vecs) = sym_eigen(c.central());
                        let tot = vals.iter().map(|v| v.max(0.0)).sum::<f64>().max(1e-300);
                        (vals[0].max(0.0) / tot, vecs[0])
                    };
                    let di = dirs[i];
                    let has_dir = norm(di) > 0.5;
                    let nb = q_index.within(&xi, h);
                    let mut num = [0.0; 3];
                    let mut den = 0.0;
                    let mut dt = Cov::default();
                    for &j in &nb {
                        // A neighbour across the sample's direction has weight 0: it adds exact
                        // zeros to every sum below, so it is skipped before the exponential.
                        let across = match (q_dirs, has_dir) {
                            (Some(qd), true) => (dot(qd[j], di).abs().powi(8) - 0.1).max(0.0),
                            _ => 1.0,
                        };
                        if across == 0.0 {
                            continue;
                        }
                        let r2 = dist2(xi, q[j]);
                        let r = r2.sqrt().max(1e-3 * h);
                        let mut a = theta(r2, h) / r * inv_density[j];
                        if let (Some(qd), true) = (q_dirs, has_dir) {
                            a *= across;
                            dt.add(qd[j], a);
                        }
                        num = add(num, scale(q[j], a));
                        den += a;
                    }
                    if den <= 0.0 {
                        return (xi, di, s);
                    }
                    let mut out = scale(num, 1.0 / den);
                    if opts.mu > 0.0 && s > 0.0 && bd > 0.0 {
                        out = add(out, scale(rep, opts.mu * s / bd));
                    }
                    let nd = if has_dir && dt.weight() > 0.0 {
                        let (_, vecs) = sym_eigen(dt.raw());
                        vecs[0]
                    } else {
                        pdir
                    };
                    (out, nd, s)
                })
                .collect();
            for (i, (p, d, s)) in new.into_iter().enumerate() {
                x[i] = p;
                dirs[i] = d;
                sigma[i] = s;
            }
        }
        h += opts.dh;
    }
    L1Skeleton {
        points: x,
        sigma,
        dirs,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn full_tube_contracts_to_its_axis() {
        // A complete tube of radius 3 cm along x: the L1-medial skeleton lies on the axis.
        let mut rng = Rng::new(3);
        let q: Vec<V3> = (0..6000)
            .map(|_| {
                let x = rng.range(0.0, 1.0);
                let a = rng.range(0.0, std::f64::consts::TAU);
                [x, 0.2 + 0.03 * a.cos(), 0.5 + 0.03 * a.sin()]
            })
            .collect();
        let x0: Vec<V3> = q.iter().step_by(30).copied().collect();
        let sk = l1_medial(
            &q,
            None,
            x0,
            &L1Options {
                h: 0.08,
                dh: 0.02,
                stages: 4,
                iterations: 12,
                mu: 0.35,
            },
            &Deadline::NONE,
        );
        let inner: Vec<usize> = (0..sk.points.len())
            .filter(|&i| sk.points[i][0] > 0.15 && sk.points[i][0] < 0.85)
            .collect();
        assert!(inner.len() > 50);
        let mut off: Vec<f64> = inner
            .iter()
            .map(|&i| (sk.points[i][1] - 0.2).hypot(sk.points[i][2] - 0.5))
            .collect();
        off.sort_by(f64::total_cmp);
        let median = off[off.len() / 2];
        let p90 = off[off.len() * 9 / 10];
        eprintln!("off axis: median {median} p90 {p90} worst {}", off[off.len() - 1]);
        assert!(
            median < 0.003 && p90 < 0.008,
            "off axis: median {median}, p90 {p90}"
        );
        let mean_sigma = inner.iter().map(|&i| sk.sigma[i]).sum::<f64>() / inner.len() as f64;
        assert!(mean_sigma > 0.8, "directionality {mean_sigma}");
    }
}
