//! Aggregation (thesis 4.3, 8.2): two bodies in contact become one rigid body, and whether
//! a contact sticks is drawn with the sticking probability.

use super::scene::{Body, Scene};
use crate::periodic::PeriodicCell;
use crate::random::Rng;
use nalgebra::{UnitQuaternion, Vector3};

/// Merges bodies `a` and `b` (indices, `a != b`) of `scene` into one rigid body in place of
/// the first of them; the other is removed. The new body keeps every sphere and its id (those
/// of `a`, then `b`), takes the smaller label, has its reference point at the centroid of
/// all its sphere centres and the identity orientation (its body frame is the world frame
/// at the merge). External torques move to the new reference point with the external
/// forces: `T = sum_k T_k + (x_k - c) x F_k`, `F_k = n_k f`, so the total load is unchanged.
///
/// In a periodic cell (`cell`), `shift` is the lattice vector that moves body `b` to its
/// image nearest body `a` (from the contact's [`super::contacts::PairGap`]): the merged
/// body joins `a` to that image, so its spheres are contiguous, and its reference point is
/// then wrapped into the cell (a lattice translation of the whole body). In free space
/// `shift` is zero. The merged body is held at rest if either body was.
pub(crate) fn merge_bodies(
    scene: &mut Scene,
    (a, b): (usize, usize),
    shift: Vector3<f64>,
    cell: Option<&PeriodicCell>,
) {
    let (first, second) = (a.min(b), a.max(b));
    // The lattice shift of the removed body relative to the kept one.
    let moved = if second == b { shift } else { -shift };
    let mut removed = scene.bodies.remove(second);
    removed.centre += moved;
    let kept = &scene.bodies[first];
    let world: Vec<Vector3<f64>> = kept
        .world_positions()
        .into_iter()
        .chain(removed.world_positions())
        .collect();
    let centre = world.iter().sum::<Vector3<f64>>() / world.len() as f64;
    let f = scene.force_per_sphere;
    let torque = [kept, &removed]
        .iter()
        .map(|body| body.torque + (body.centre - centre).cross(&(f * body.offsets.len() as f64)))
        .sum();
    let labels = (kept.label, removed.label);
    let wrapped = cell.map_or(centre, |cell| super::cell::wrap_point(cell, &centre));
    let merged = Body {
        label: labels.0.min(labels.1),
        centre: wrapped,
        orientation: UnitQuaternion::identity(),
        offsets: world.iter().map(|p| p - centre).collect(),
        sphere_ids: kept
            .sphere_ids
            .iter()
            .chain(&removed.sphere_ids)
            .copied()
            .collect(),
        torque,
    };
    let merged_label = merged.label;
    scene.bodies[first] = merged;
    if scene.held.iter().any(|&l| l == labels.0 || l == labels.1) {
        scene.held.retain(|&l| l != labels.0 && l != labels.1);
        scene.held.push(merged_label);
    }
    scene
        .non_sticking
        .retain(|&(x, y)| ![x, y].iter().any(|l| *l == labels.0 || *l == labels.1));
    scene.clear_caches();
}

/// Whether a contact sticks: `u < p` for a uniform `u` drawn by a generator seeded from
/// `seed`, the contact time and the two sphere ids, so a run repeats its outcomes exactly
/// and successive contacts (and successive calls) draw independently. `p = 1` always
/// sticks, `p = 0` never.
pub(crate) fn sticks(probability: f64, seed: u64, t: f64, spheres: [usize; 2]) -> bool {
    let key = seed
        ^ t.to_bits().rotate_left(29)
        ^ (spheres[0] as u64).rotate_left(7)
        ^ (spheres[1] as u64).rotate_left(41);
    Rng::new(key).uniform() < probability
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merge_keeps_spheres_ids_and_the_total_load() {
        let body = |label: i64, x: f64, ids: Vec<usize>| Body {
            label,
            centre: Vector3::new(x, 0.0, 0.0),
            orientation: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3 * x),
            offsets: vec![Vector3::zeros(), Vector3::new(0.0, 2.0, 0.0)],
            sphere_ids: ids,
            torque: Vector3::new(0.0, 0.0, x),
        };
        let mut scene =
            Scene::new(vec![body(4, 0.0, vec![0, 1]), body(2, 5.0, vec![2, 3])]).unwrap();
        let before = scene.world_positions();
        let load = |s: &Scene, about: Vector3<f64>| -> Vector3<f64> {
            s.bodies
                .iter()
                .map(|b| {
                    b.torque
                        + (b.centre - about).cross(&(s.force_per_sphere * b.offsets.len() as f64))
                })
                .sum()
        };
        let torque_before = load(&scene, Vector3::zeros());
        merge_bodies(&mut scene, (1, 0), Vector3::zeros(), None);
        assert_eq!(scene.bodies.len(), 1);
        let merged = &scene.bodies[0];
        assert_eq!(merged.label, 2);
        assert_eq!(merged.sphere_ids, vec![0, 1, 2, 3]);
        for (p, q) in scene.world_positions().iter().zip(&before) {
            assert!((p - q).norm() < 1e-14);
        }
        assert!(merged.offsets.iter().sum::<Vector3<f64>>().norm() < 1e-14);
        assert!((load(&scene, Vector3::zeros()) - torque_before).norm() < 1e-14);
        assert!(sticks(1.0, 3, 0.5, [0, 1]) && !sticks(0.0, 3, 0.5, [0, 1]));
        let hits = (0..2000)
            .filter(|&k| sticks(0.3, 11, k as f64 * 0.01, [1, 2]))
            .count();
        // Binomial(2000, 0.3): mean 600, sigma 20.5; 5 sigma.
        assert!((hits as f64 - 600.0).abs() < 103.0, "{hits}");
    }
}
