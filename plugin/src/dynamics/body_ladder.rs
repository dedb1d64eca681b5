//! The body-level model ladder: bodies interact at the level their separation needs
//! (DESIGN section 3, rung 1 per body).
//!
//! Bodies whose bounding spheres are closer than `near_gap` times the larger bounding radius
//! form a *near group* (transitively) and are solved together with the full sphere-level
//! model, lubrication between their spheres included. Groups interact through their far
//! fields only: each group answers its loads and the linear ambient flow `a = (U, Omega, E)`
//! at its centre with its body velocities and what its spheres exert on the fluid,
//! `g_h = W_h F_h + Z_h E_h` ([`GroupResponse`]); the flow a group receives is the sum of
//! the other groups' sphere fields taken at its centre, `a_g = sum_h T_gh g_h`, with the
//! blocks `T_gh = [K(c_g - x_i)]` of [`write_pair_fts_sized`] (Rotne-Prager fields with
//! stresslets, Faxén size of the receiving group). Only the strains are unknown, which
//! leaves one dense system of 5 unknowns per group,
//!
//! ```text
//! E_g - sum_{h != g} T^E_gh Z_h E_h = sum_{h != g} T^E_gh W_h F_h,
//! ```
//!
//! after which each body moves with the flow at its group plus its response. A lone body's
//! response is computed once per geometry in its body frame (rung 1) and rotated:
//! velocities and forces with `Q`, strains and stresslets with [`basis5_rotation`]; a near
//! group of several bodies is solved afresh at every evaluation.
//!
//! Exact limits (tested): one group is the full dense solve; isolated single spheres with the
//! `rpy-fts` model are the dense `rpy-fts` solve (the coupling is then its pair block). What
//! it leaves out between groups is the variation of the received flow across a group beyond
//! linear (relative size `(R_g / d)^2` of the coupling, `R_g` the receiving group's radius)
//! and lubrication between groups; `docs/performance.md` charts the error against
//! `near_gap`.

use super::lie::{Pose, Twist};
use super::report::DynamicsError;
use super::scene::{Body, Scene};
use super::velocities::{full_twists, WarmStart};
use crate::geometry::Configuration;
use crate::mobility::{write_pair_fts_sized, BlockFts};
use crate::stokesian::{GroupResponse, SdOptions};
use crate::tensor::{basis5_rotation, FTS_DOF};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix5, SMatrix, SVector, UnitQuaternion, Vector3};

/// Default `near_gap`: bodies whose bounding spheres are closer than this many larger
/// bounding radii are solved together (measured: body velocities within 1% of the full
/// dense solve; see `docs/performance.md`).
pub const DEFAULT_NEAR_GAP: f64 = 1.0;

/// One body's response in its own frame, kept while its geometry and the model are unchanged.
#[derive(Debug, Clone)]
pub(crate) struct BodyResponse {
    sd: SdOptions,
    offsets: Vec<Vector3<f64>>,
    /// Bounding radius about the centroid (largest centre distance plus 1).
    radius: f64,
    response: GroupResponse,
}

impl BodyResponse {
    fn new(body: &Body, sd: &SdOptions) -> Result<Self, DynamicsError> {
        let config = Configuration::single_body(body.offsets.clone())?;
        let response = GroupResponse::new(&config, sd)?;
        let radius = 1.0
            + body
                .offsets
                .iter()
                .map(|d| (d - response.centre).norm())
                .fold(0.0, f64::max);
        Ok(Self {
            sd: *sd,
            offsets: body.offsets.clone(),
            radius,
            response,
        })
    }

    fn is_for(&self, body: &Body, sd: &SdOptions) -> bool {
        self.sd == *sd && self.offsets == body.offsets
    }

    /// The body's centroid in the world frame for reference point `x` and orientation `q`.
    fn centre_at(&self, x: &Vector3<f64>, q: &UnitQuaternion<f64>) -> Vector3<f64> {
        x + q * self.response.centre
    }

    /// The response in the world frame for orientation `q` (body frame to world) with the
    /// body's reference point at `x`.
    fn rotated(&self, x: &Vector3<f64>, q: &UnitQuaternion<f64>) -> GroupResponse {
        let r = q.to_rotation_matrix().into_inner();
        let strain_rotation = basis5_rotation(&r);
        let g6 = block_diagonal(&r, None, 6);
        let g11 = block_diagonal(&r, Some(&strain_rotation), FTS_DOF);
        let d5 = DMatrix::from_column_slice(5, 5, strain_rotation.as_slice());
        let b = &self.response;
        let centre = self.centre_at(x, q);
        // Each sphere's 11 rows turn with diag(Q, Q, D).
        let per_sphere = |m: &DMatrix<f64>| {
            let mut out = m.clone();
            for i in 0..b.arms.len() {
                let rows = m.rows(FTS_DOF * i, FTS_DOF);
                out.rows_mut(FTS_DOF * i, FTS_DOF).copy_from(&(&g11 * rows));
            }
            out
        };
        GroupResponse {
            centre,
            body_centres: vec![centre],
            mobility: &g6 * &b.mobility * g6.transpose(),
            strain_velocity: &g6 * &b.strain_velocity * d5.transpose(),
            arms: b.arms.iter().map(|r| q * r).collect(),
            sphere_forces_by_load: per_sphere(&b.sphere_forces_by_load) * g6.transpose(),
            sphere_forces_by_strain: per_sphere(&b.sphere_forces_by_strain) * d5.transpose(),
            size2: b.size2,
        }
    }
}

/// `diag(Q, Q[, D])` as a dense `n x n` matrix.
fn block_diagonal(q: &Matrix3<f64>, d: Option<&Matrix5<f64>>, n: usize) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(n, n);
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(q);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(q);
    if let Some(d) = d {
        m.fixed_view_mut::<5, 5>(6, 6).copy_from(d);
    }
    m
}

/// The ladder's state in a scene: its threshold and every body's cached response.
#[derive(Debug, Clone)]
pub(crate) struct LadderCache {
    near_gap: f64,
    bodies: Vec<BodyResponse>,
}

impl LadderCache {
    /// The cache for the scene's bodies, reusing `old` entries whose geometry is unchanged.
    pub(crate) fn refreshed(
        old: Option<LadderCache>,
        scene: &Scene,
        sd: &SdOptions,
        near_gap: f64,
    ) -> Result<Self, DynamicsError> {
        let mut old = old.map(|c| c.bodies).unwrap_or_default();
        let bodies = scene
            .bodies
            .iter()
            .map(|body| match old.iter().position(|r| r.is_for(body, sd)) {
                Some(i) => Ok(old.swap_remove(i)),
                None => BodyResponse::new(body, sd),
            })
            .collect::<Result<_, _>>()?;
        Ok(Self { near_gap, bodies })
    }
}

/// The near groups of bodies with centroids `centres`, bounding radii `radii` and `weights`
/// spheres: starting from one group per body, two groups whose bounding spheres (about the
/// groups' sphere centroids) are closer than `near_gap` times the larger of their radii are
/// joined, until no pair is; so every pair of groups is at least that far apart, which is
/// what the coupling's linear flow across a group needs. Indices into the bodies, each group
/// ascending, groups ordered by their first body.
fn near_groups(
    centres: &[Vector3<f64>],
    radii: &[f64],
    weights: &[usize],
    near_gap: f64,
) -> Vec<Vec<usize>> {
    let mut groups: Vec<Vec<usize>> = (0..centres.len()).map(|b| vec![b]).collect();
    let bounds = |members: &[usize]| {
        let weight: usize = members.iter().map(|&b| weights[b]).sum();
        let centre = members
            .iter()
            .map(|&b| centres[b] * weights[b] as f64)
            .sum::<Vector3<f64>>()
            / weight as f64;
        let radius = members
            .iter()
            .map(|&b| (centres[b] - centre).norm() + radii[b])
            .fold(0.0, f64::max);
        (centre, radius)
    };
    'join: loop {
        let spheres: Vec<_> = groups.iter().map(|g| bounds(g)).collect();
        for a in 0..groups.len() {
            for b in a + 1..groups.len() {
                let ((ca, ra), (cb, rb)) = (spheres[a], spheres[b]);
                if (ca - cb).norm() - ra - rb < near_gap * ra.max(rb) {
                    let joined = groups.swap_remove(b);
                    groups[a].extend(joined);
                    groups[a].sort_unstable();
                    groups.sort_unstable_by_key(|g| g[0]);
                    continue 'join;
                }
            }
        }
        return groups;
    }
}

/// Body velocities of `scene` at `poses` by the ladder (module doc), each about the body's
/// reference point.
pub(crate) fn ladder_twists(
    scene: &Scene,
    cache: &LadderCache,
    poses: &[Pose],
    sd: &SdOptions,
    warm: &mut WarmStart,
) -> Result<Vec<Twist>, DynamicsError> {
    let centres: Vec<Vector3<f64>> = cache
        .bodies
        .iter()
        .zip(poses)
        .map(|(r, p)| r.centre_at(&p.x, &p.q))
        .collect();
    let radii: Vec<f64> = cache.bodies.iter().map(|r| r.radius).collect();
    let weights: Vec<usize> = scene.bodies.iter().map(|b| b.offsets.len()).collect();
    let groups = near_groups(&centres, &radii, &weights, cache.near_gap);
    if groups.len() == 1 {
        // Every body in one near group: the ladder is the whole scene's dense solve, whose
        // body resistance alone answers the loads (no flow to pass on, no strain columns).
        // A laddered scene has no bounced pairs, so there is no contact zone (0).
        return full_twists(scene, poses, sd, 0.0, warm);
    }
    let responses = groups
        .iter()
        .map(|members| match members.as_slice() {
            [b] => Ok(cache.bodies[*b].rotated(&poses[*b].x, &poses[*b].q)),
            _ => group_response(scene, poses, members, sd),
        })
        .collect::<Result<Vec<_>, DynamicsError>>()?;
    // External load [F, T] of every body, torque about its centroid.
    let load = |b: usize, c: &Vector3<f64>| -> DVector<f64> {
        let body = &scene.bodies[b];
        let force = scene.force_per_sphere * body.offsets.len() as f64;
        let torque = body.torque + (poses[b].x - c).cross(&force);
        DVector::from_iterator(6, force.iter().chain(torque.iter()).copied())
    };
    let loads: Vec<DVector<f64>> = groups
        .iter()
        .zip(&responses)
        .map(|(members, r)| {
            let parts: Vec<DVector<f64>> = members
                .iter()
                .zip(&r.body_centres)
                .map(|(&b, c)| load(b, c))
                .collect();
            DVector::from_iterator(
                6 * members.len(),
                parts.iter().flat_map(|p| p.iter().copied()),
            )
        })
        .collect();
    let flows = received_flows(&responses, &loads)?;
    let mut twists = vec![
        Twist {
            v: Vector3::zeros(),
            w: Vector3::zeros()
        };
        scene.bodies.len()
    ];
    for (g, (members, r)) in groups.iter().zip(&responses).enumerate() {
        let ambient = &flows[g];
        let vector = |v: &[f64], at: usize| Vector3::from_column_slice(&v[at..at + 3]);
        let (u, omega) = (vector(ambient.as_slice(), 0), vector(ambient.as_slice(), 3));
        let strain = DVector::from_column_slice(&ambient.as_slice()[6..]);
        let own = &r.mobility * &loads[g] + &r.strain_velocity * strain;
        for (k, (&b, c)) in members.iter().zip(&r.body_centres).enumerate() {
            let v = u + omega.cross(&(c - r.centre)) + vector(own.as_slice(), 6 * k);
            let w = omega + vector(own.as_slice(), 6 * k + 3);
            twists[b] = Twist {
                v: v + w.cross(&(poses[b].x - c)),
                w,
            };
        }
    }
    Ok(twists)
}

/// The response of the near group `members`, solved together at `poses`.
fn group_response(
    scene: &Scene,
    poses: &[Pose],
    members: &[usize],
    sd: &SdOptions,
) -> Result<GroupResponse, DynamicsError> {
    let mut positions = Vec::new();
    let mut labels = Vec::new();
    for (k, &b) in members.iter().enumerate() {
        let (body, pose) = (&scene.bodies[b], &poses[b]);
        positions.extend(body.offsets.iter().map(|d| pose.x + pose.q * d));
        labels.extend(std::iter::repeat_n(k as i64, body.offsets.len()));
    }
    Ok(GroupResponse::new(
        &Configuration::new(positions, &labels)?,
        sd,
    )?)
}

/// The flow every group receives from the others (module doc): `a_g` for each group, from
/// the loads `F_h` of the bodies of each group.
fn received_flows(
    responses: &[GroupResponse],
    loads: &[DVector<f64>],
) -> Result<Vec<Flow>, DynamicsError> {
    let n = responses.len();
    // What each group's spheres exert under its loads, W_h F_h.
    let emitted: Vec<DVector<f64>> = responses
        .iter()
        .zip(loads)
        .map(|(r, f)| &r.sphere_forces_by_load * f)
        .collect();
    // Per ordered pair (g, h): T_gh W_h F_h (summed over h) and T_gh Z_h.
    let mut from_loads = vec![Flow::zeros(); n];
    let mut per_strain = vec![FlowPerStrain::zeros(); n * n];
    let mut k = BlockFts::zeros();
    for (g, to) in responses.iter().enumerate() {
        let size2 = 0.5 * (to.size2 + 1.0);
        for (h, from) in responses.iter().enumerate().filter(|&(h, _)| h != g) {
            for (i, arm) in from.arms.iter().enumerate() {
                write_pair_fts_sized(&(to.centre - from.centre - arm), size2, &mut k);
                from_loads[g] += k * emitted[h].fixed_rows::<FTS_DOF>(FTS_DOF * i);
                per_strain[g * n + h] += k * from
                    .sphere_forces_by_strain
                    .fixed_view::<FTS_DOF, 5>(FTS_DOF * i, 0);
            }
        }
    }
    // E_g - sum_h T^E_gh Z_h E_h = T^E_gh W_h F_h.
    let mut a = DMatrix::<f64>::identity(5 * n, 5 * n);
    let mut rhs = DVector::zeros(5 * n);
    for g in 0..n {
        rhs.fixed_rows_mut::<5>(5 * g)
            .copy_from(&from_loads[g].fixed_rows::<5>(6));
        for h in (0..n).filter(|&h| h != g) {
            let block = -per_strain[g * n + h].fixed_rows::<5>(6);
            a.fixed_view_mut::<5, 5>(5 * g, 5 * h).copy_from(&block);
        }
    }
    let strains = match n {
        1 => rhs,
        _ => a.lu().solve(&rhs).ok_or_else(|| {
            DynamicsError::Options("the body-level coupling of the groups is singular".into())
        })?,
    };
    Ok((0..n)
        .map(|g| {
            (0..n).filter(|&h| h != g).fold(from_loads[g], |acc, h| {
                acc + per_strain[g * n + h] * strains.fixed_rows::<5>(5 * h)
            })
        })
        .collect())
}

/// The flow `(U, Omega, E)` a group receives, and its part per unit strain of a source.
type Flow = SVector<f64, FTS_DOF>;
type FlowPerStrain = SMatrix<f64, FTS_DOF, 5>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::velocities::{full_twists, poses, WarmStart};
    use crate::geometry::random_cluster;
    use crate::stokesian::Model;

    /// Bodies of `random_cluster` trees with the given sizes, centred at `centres`, each
    /// turned by its own rotation (so body frames differ from the world frame).
    fn scene_of(sizes: &[usize], centres: &[Vector3<f64>]) -> Scene {
        let bodies = sizes
            .iter()
            .zip(centres)
            .enumerate()
            .map(|(b, (&n, c))| Body {
                label: b as i64,
                centre: *c,
                orientation: UnitQuaternion::from_euler_angles(
                    0.4 * b as f64,
                    1.3,
                    -0.7 * b as f64,
                ),
                offsets: random_cluster(n, 40 + b as u64, 0.0, 0.0),
                sphere_ids: (0..n).map(|i| 100 * b + i).collect(),
                torque: Vector3::new(0.1, 0.0, -0.2 * b as f64),
            })
            .collect();
        let mut scene = Scene::new(bodies).unwrap();
        scene.force_per_sphere = Vector3::new(0.3, -1.0, 0.1);
        scene
    }

    fn ladder(scene: &mut Scene, sd: &SdOptions, near_gap: f64) -> Vec<Twist> {
        let cache = LadderCache::refreshed(None, scene, sd, near_gap).unwrap();
        ladder_twists(scene, &cache, &poses(scene), sd, &mut WarmStart::default()).unwrap()
    }

    /// Largest velocity difference over the bodies, relative to the largest speed.
    fn difference(a: &[Twist], b: &[Twist]) -> f64 {
        let scale = a.iter().map(|t| t.v.norm()).fold(0.0, f64::max);
        a.iter()
            .zip(b)
            .map(|(x, y)| (x.v - y.v).norm().max((x.w - y.w).norm()))
            .fold(0.0, f64::max)
            / scale
    }

    #[test]
    fn one_near_group_is_the_full_dense_solve() {
        // Every body in one group: the group's own response (R Sigma by two solves, then
        // R_b^-1) answers the loads as the dense body resistance (Y^T Y by one solve) does,
        // up to rounding. (`ladder_twists` itself hands such a scene to the dense solve.)
        // The bodies' touching spheres (gap 1e-6 a) give pair entries up to 2.5e5 and a
        // resistance conditioned to match, so rounding reaches ~1e-11 of the velocities
        // (8.5e-12 with directly evaluated pairs, 1.3e-11 with the tables): tolerance 5e-11.
        let centres = [
            Vector3::zeros(),
            Vector3::new(7.0, 1.0, 0.0),
            Vector3::new(1.0, 8.0, 2.0),
        ];
        let scene = scene_of(&[5, 3, 4], &centres);
        let sd = SdOptions::default();
        let p = poses(&scene);
        let response = group_response(&scene, &p, &[0, 1, 2], &sd).unwrap();
        let mut loads = Vec::new();
        for ((body, pose), c) in scene.bodies.iter().zip(&p).zip(&response.body_centres) {
            let force = scene.force_per_sphere * body.offsets.len() as f64;
            let torque = body.torque + (pose.x - c).cross(&force);
            loads.extend(force.iter().chain(torque.iter()));
        }
        let grouped = &response.mobility * DVector::from_vec(loads.clone());
        let mut positions = Vec::new();
        let mut labels = Vec::new();
        for (k, (body, pose)) in scene.bodies.iter().zip(&p).enumerate() {
            positions.extend(body.offsets.iter().map(|d| pose.x + pose.q * d));
            labels.extend(std::iter::repeat_n(k as i64, body.offsets.len()));
        }
        let config = Configuration::new(positions, &labels).unwrap();
        let dense = crate::stokesian::StokesianSystem::new(&config, &sd)
            .unwrap()
            .body_velocities(&loads)
            .unwrap();
        let scale = dense.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let d = grouped
            .iter()
            .zip(&dense)
            .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()))
            / scale;
        assert!(d < 5e-11, "{d:e}");
        // And the ladder's answer for the scene is that dense solve.
        let mut laddered = scene_of(&[5, 3, 4], &centres);
        let twists = ladder(&mut laddered, &sd, 1e6);
        let full = full_twists(
            &laddered,
            &poses(&laddered),
            &sd,
            0.0,
            &mut WarmStart::default(),
        )
        .unwrap();
        assert!(difference(&full, &twists) < 5e-11);
    }

    #[test]
    fn lone_spheres_with_rpy_fts_are_the_dense_rpy_fts_solve() {
        // Single spheres, each its own group: the group response is the sphere's self
        // mobility and the coupling (Faxén size 1) is the rpy-fts pair block, so the coupled
        // 11-per-group system is the dense grand mobility problem itself (rounding: 1e-11).
        let centres = [
            Vector3::zeros(),
            Vector3::new(3.1, 0.4, 0.0),
            Vector3::new(-0.5, 3.3, 1.0),
            Vector3::new(1.0, 1.2, -3.4),
        ];
        let mut scene = scene_of(&[1, 1, 1, 1], &centres);
        let sd = SdOptions {
            model: Model::RpyFts,
            ..SdOptions::default()
        };
        let dense =
            full_twists(&scene, &poses(&scene), &sd, 0.0, &mut WarmStart::default()).unwrap();
        let laddered = ladder(&mut scene, &sd, 1e-6);
        assert!(
            difference(&dense, &laddered) < 1e-11,
            "{dense:?} {laddered:?}"
        );
    }

    #[test]
    fn a_rotated_body_frame_response_is_the_world_frame_response() {
        // The cached body-frame response turned by Q against the response computed afresh
        // for the world positions (frame covariance). Touching spheres: the SD evaluation
        // itself reproduces only to about 1e-10 between frames (see body_frame.rs), so the
        // bound is 5e-10 of the largest entry.
        let scene = scene_of(&[6], &[Vector3::new(1.0, -2.0, 0.5)]);
        let sd = SdOptions::default();
        let body = &scene.bodies[0];
        let cached = BodyResponse::new(body, &sd).unwrap();
        let turned = cached.rotated(&body.centre, &body.orientation);
        let world = Configuration::single_body(body.world_positions()).unwrap();
        let fresh = GroupResponse::new(&world, &sd).unwrap();
        assert!((turned.centre - fresh.centre).norm() < 1e-12);
        assert!((turned.size2 - fresh.size2).abs() < 1e-12);
        for (a, b) in turned.arms.iter().zip(&fresh.arms) {
            assert!((a - b).norm() < 1e-12);
        }
        for (a, b) in [
            (&turned.mobility, &fresh.mobility),
            (&turned.strain_velocity, &fresh.strain_velocity),
            (&turned.sphere_forces_by_load, &fresh.sphere_forces_by_load),
            (
                &turned.sphere_forces_by_strain,
                &fresh.sphere_forces_by_strain,
            ),
        ] {
            assert!((a - b).amax() < 5e-10 * b.amax(), "{a} {b}");
        }
    }

    #[test]
    fn groups_are_joined_until_every_pair_of_groups_is_far() {
        // Radii 2, one sphere each, on a line: body gaps 1.0 (0-1) and 5.0 (1-2).
        let centres = [
            Vector3::zeros(),
            Vector3::new(5.0, 0.0, 0.0),
            Vector3::new(14.0, 0.0, 0.0),
        ];
        let groups = |near_gap| near_groups(&centres, &[2.0; 3], &[1; 3], near_gap);
        // Threshold 0.4 * 2 = 0.8: nothing joins.
        assert_eq!(groups(0.4), vec![vec![0], vec![1], vec![2]]);
        // 0.6 * 2 = 1.2 joins 0 and 1; their group (centre 2.5, radius 4.5) is 5.0 from
        // body 2, more than 0.6 * 4.5 = 2.7.
        assert_eq!(groups(0.6), vec![vec![0, 1], vec![2]]);
        // 1.2: the group {0, 1} is within 1.2 * 4.5 = 5.4 of body 2 and takes it, although
        // body 1 alone is 5.0 from body 2, more than 1.2 * 2 = 2.4.
        assert_eq!(groups(1.2), vec![vec![0, 1, 2]]);
    }

    #[test]
    fn a_laddered_run_keeps_the_body_velocities_within_one_percent_of_the_dense_solve() {
        // A shortened main-job scene: four trees of 3-6 spheres stacked 16-18 a apart, the
        // larger ones above, settling with RK4 under the default ladder (sd-fts-inter, the
        // main job's model). At every 10th step the ladder's velocities against the dense
        // solve of the same state: within 1% of the fastest body, the issue's bound (the
        // documented run of examples/body_ladder_study.rs measures 0.5% on the full job).
        let centres = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1.0, 16.0, 0.0),
            Vector3::new(-1.0, 32.5, 0.5),
            Vector3::new(0.5, 50.0, -0.5),
        ];
        let mut scene = scene_of(&[3, 4, 5, 6], &centres);
        let sd = SdOptions {
            model: Model::SdFtsInter,
            ..SdOptions::default()
        };
        let options = crate::dynamics::AdvanceOptions {
            dt: 0.25,
            sd,
            ..Default::default()
        };
        let cache = LadderCache::refreshed(None, &scene, &sd, DEFAULT_NEAR_GAP).unwrap();
        let radii: Vec<f64> = cache.bodies.iter().map(|b| b.radius).collect();
        let centres: Vec<_> = cache
            .bodies
            .iter()
            .zip(&scene.bodies)
            .map(|(r, b)| r.centre_at(&b.centre, &b.orientation))
            .collect();
        let groups = near_groups(&centres, &radii, &[3, 4, 5, 6], DEFAULT_NEAR_GAP);
        assert!(
            groups.len() > 2,
            "the scene must exercise the far coupling: {groups:?} {radii:?}"
        );
        let mut step = 0;
        let mut worst: f64 = 0.0;
        crate::dynamics::advance_observed(&mut scene, 7.5, &options, |state, twists| {
            step += 1;
            if step % 10 == 0 {
                let dense =
                    full_twists(state, &poses(state), &sd, 0.0, &mut WarmStart::default()).unwrap();
                worst = worst.max(difference(&dense, twists));
            }
            std::ops::ControlFlow::Continue(())
        })
        .unwrap();
        assert_eq!(step, 30);
        assert!(worst < 0.01, "worst body velocity error {worst}");
    }
}
