//! Pose selection for calibration: `count` poses in a region that keep every limit (stroke
//! margin, joint angles, the T1 condition) and make the identification well conditioned.
//!
//! Candidates are drawn uniformly in the region's box of the six pose coordinates (a fixed
//! seed: the same request gives the same poses) and kept when the nominal machine reaches them
//! within every limit. Each candidate's measurement is linearised at the nominal machine
//! ([`super::residual`]) and whitened by its noise, exactly as the fit does. The selection is
//! greedy D-optimal: each step adds the candidate that most increases log det of the
//! information matrix (columns scaled to unit mean information per candidate; a small ridge
//! makes the first steps well posed), i.e. maximises log det(I + A M⁻¹ Aᵀ); then exchange
//! passes lower the condition number itself (see `exchange`). The reported
//! `condition` is the one [`super::calibrate`] reports for measurements at these poses (the
//! column-scaled weighted Jacobian, its identifiable part); `random_condition` is that of the
//! first `count` random candidates, for comparison.

use nalgebra::{DMatrix, Vector3};

use super::CalibrationError;
use super::params::{Groups, Parameters};
use super::residual::{BallBar, Measurement, Noise, Observation, PointObservation, linearize};
use crate::cancel::Cancel;
use crate::checks::violations;
use crate::kinematics::{LinkModel, PoseState, inverse_kinematics, inverse_kinematics_position, singularity};
use crate::model::{Pose, Robot, RobotSpec};

/// Half-widths of the default region about the home pose: ±80 mm in x and y, ±40 mm in z,
/// ±0.12 rad in each angle.
pub const DEFAULT_HALF_WIDTH: [f64; 6] = [0.08, 0.08, 0.04, 0.12, 0.12, 0.12];
/// Random draws per wanted candidate before the region is declared too small.
const DRAWS_PER_CANDIDATE: usize = 50;
/// Ridge of the information matrix (units of the mean information of one candidate).
const RIDGE: f64 = 1e-6;

/// What the instrument will measure at each pose.
#[derive(Debug, Clone, PartialEq)]
pub enum Probe {
    /// The pose of C (6-DOF tracker probe).
    Pose,
    /// These targets (platform frame, m).
    Points(Vec<Vector3<f64>>),
    /// A ball bar from `base` (base frame) to `platform` (platform frame).
    BallBar {
        /// Base-side ball (m).
        base: Vector3<f64>,
        /// Platform-side ball (m).
        platform: Vector3<f64>,
    },
}

/// A box of poses: each coordinate within `[min[k], max[k]]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Region {
    /// Lower corner.
    pub min: Pose,
    /// Upper corner.
    pub max: Pose,
}

impl Region {
    /// `pose` ± [`DEFAULT_HALF_WIDTH`].
    pub fn about(pose: &Pose) -> Self {
        Self {
            min: std::array::from_fn(|k| pose[k] - DEFAULT_HALF_WIDTH[k]),
            max: std::array::from_fn(|k| pose[k] + DEFAULT_HALF_WIDTH[k]),
        }
    }
}

/// Options of [`select_poses`].
#[derive(Debug, Clone, PartialEq)]
pub struct SelectOptions {
    /// Poses wanted.
    pub count: usize,
    /// The measurement kind.
    pub probe: Probe,
    /// Where to look.
    pub region: Region,
    /// Noise, for the weights.
    pub noise: Noise,
    /// The parameter groups to be fitted.
    pub groups: Groups,
    /// Random candidates that keep every limit, to choose from (at least `count`).
    pub candidates: usize,
    /// Seed of the candidates.
    pub seed: u64,
}

/// The chosen poses.
#[derive(Debug, Clone, PartialEq)]
pub struct Selection {
    /// `count` poses, in the order chosen.
    pub poses: Vec<Pose>,
    /// Condition number of the identification with these poses.
    pub condition: f64,
    /// Its numerical rank.
    pub rank: usize,
    /// Condition number with `count` random poses of the region that keep every limit.
    pub random_condition: f64,
    /// Rank with them.
    pub random_rank: usize,
}

/// SplitMix64: a small deterministic generator (no dependency, the same poses everywhere).
struct SplitMix(u64);

impl SplitMix {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Whether the nominal machine reaches `pose` within every limit (stroke margin, joint
/// angles, T1 condition).
pub fn within_limits(robot: &Robot, pose: &Pose) -> bool {
    let Ok(kin) = inverse_kinematics(robot, &PoseState::at_rest(*pose), LinkModel::Slender) else {
        return false;
    };
    let Ok(sg) = singularity(robot, pose) else { return false };
    violations(robot, &kin, None, Some(&sg)).is_empty()
}

/// The measurement the nominal machine would give at `pose` (exact readings).
pub fn nominal_measurement(robot: &Robot, pose: &Pose, probe: &Probe) -> Option<Measurement> {
    let (lambda, _) = inverse_kinematics_position(robot, pose).ok()?;
    let r = crate::frames::rotation(pose[3], pose[4], pose[5]);
    let c = Vector3::new(pose[0], pose[1], pose[2]);
    let observation = match probe {
        Probe::Pose => Observation::Pose(*pose),
        Probe::Points(ts) => Observation::Points(
            ts.iter().map(|t| PointObservation { target: *t, position: c + r * t }).collect(),
        ),
        Probe::BallBar { base, platform } => {
            let length = (c + r * platform - base).norm();
            Observation::BallBar(BallBar { base: *base, platform: *platform, length })
        }
    };
    Some(Measurement { slider_position: lambda, observation })
}

/// A candidate's whitened rows in the selected parameters.
fn whitened_rows(
    robot: &Robot,
    params: &Parameters,
    m: &Measurement,
    noise: &Noise,
    sel: &[usize],
) -> Option<DMatrix<f64>> {
    let b = linearize(robot, params, m, "poses", 0, None, noise).ok()?;
    let n = b.residual.len();
    let l = b.covariance.clone().cholesky()?;
    let w = l.l().solve_lower_triangular(&DMatrix::identity(n, n))?;
    let j = DMatrix::from_fn(n, sel.len(), |r, c| b.jacobian[(r, sel[c])]);
    Some(w * j)
}

/// Rank and condition number (identifiable part, relative singular-value tolerance
/// [`super::solve::RANK_TOLERANCE`]) of the stacked rows with unit column norms: the
/// `condition` [`super::calibrate`] reports.
pub(crate) fn scaled_condition(rows: &[&DMatrix<f64>]) -> (usize, f64) {
    let p = rows.first().map_or(0, |r| r.ncols());
    let m: usize = rows.iter().map(|r| r.nrows()).sum();
    let mut j = DMatrix::zeros(m, p);
    let mut at = 0;
    for r in rows {
        j.view_mut((at, 0), (r.nrows(), p)).copy_from(r);
        at += r.nrows();
    }
    for c in 0..p {
        let n = j.column(c).norm();
        if n > 0.0 {
            j.column_mut(c).scale_mut(1.0 / n);
        }
    }
    let mut sv: Vec<f64> = j.singular_values().iter().copied().collect();
    sv.sort_by(|a, b| b.total_cmp(a));
    let Some(&top) = sv.first() else { return (0, f64::INFINITY) };
    let rank = sv.iter().filter(|s| **s > super::solve::RANK_TOLERANCE * top).count();
    (rank, if rank > 0 { top / sv[rank - 1] } else { f64::INFINITY })
}

/// log det(I + A M⁻¹ Aᵀ) for the whitened, scaled rows A of a candidate.
fn gain(a: &DMatrix<f64>, m_inv: &DMatrix<f64>) -> f64 {
    let k = a * m_inv * a.transpose() + DMatrix::identity(a.nrows(), a.nrows());
    match k.cholesky() {
        Some(l) => 2.0 * l.l().diagonal().iter().map(|d| d.ln()).sum::<f64>(),
        None => f64::NEG_INFINITY,
    }
}

/// The information matrix JᵀJ of the chosen rows.
fn information(rows: &[DMatrix<f64>], chosen: &[usize]) -> DMatrix<f64> {
    let p = rows[0].ncols();
    chosen.iter().fold(DMatrix::zeros(p, p), |m, &c| m + rows[c].transpose() * &rows[c])
}

/// The scaling D = diag(M_jj)^(-1/2), and the eigen-decomposition of D M D (the Gram matrix of
/// the unit-norm columns: its eigenvalues are the squared singular values [`scaled_condition`]
/// takes), eigenvalues in increasing order.
fn normalized_eigen(m: &DMatrix<f64>) -> (Vec<f64>, Vec<f64>, DMatrix<f64>) {
    let p = m.ncols();
    let d: Vec<f64> = (0..p).map(|j| if m[(j, j)] > 0.0 { 1.0 / m[(j, j)].sqrt() } else { 1.0 }).collect();
    let n = DMatrix::from_fn(p, p, |i, j| m[(i, j)] * d[i] * d[j]);
    let e = n.symmetric_eigen();
    let mut order: Vec<usize> = (0..p).collect();
    order.sort_by(|&a, &b| e.eigenvalues[a].total_cmp(&e.eigenvalues[b]));
    let values = order.iter().map(|&k| e.eigenvalues[k]).collect();
    let vectors = DMatrix::from_fn(p, p, |r, c| e.eigenvectors[(r, order[c])]);
    (d, values, vectors)
}

/// sqrt(largest / smallest) eigenvalue of D M D: the condition number of the unit-norm
/// columns (infinite when rank-deficient beyond the rank tolerance).
fn gram_condition(values: &[f64]) -> f64 {
    let (lo, hi) = (values[0], values[values.len() - 1]);
    let tol = super::solve::RANK_TOLERANCE * super::solve::RANK_TOLERANCE * hi;
    if lo > tol { (hi / lo).sqrt() } else { f64::INFINITY }
}

/// Exchange passes on the condition number itself: the least-determined direction v of the
/// normalised information matrix is the one to strengthen; the unused candidate that sees it
/// most, ||A_c D v||², replaces the chosen pose that sees it least, when the condition number
/// drops (tried against the five weakest chosen poses); stops when no exchange helps.
fn exchange(
    rows: &[DMatrix<f64>],
    chosen: &mut [usize],
    used: &mut [bool],
    cancel: &Cancel,
) -> Result<(), CalibrationError> {
    let mut m = information(rows, chosen);
    let (mut d, mut values, mut vectors) = normalized_eigen(&m);
    let mut cond = gram_condition(&values);
    for _ in 0..4 * chosen.len() {
        cancel.check()?;
        let u = DMatrix::from_fn(d.len(), 1, |j, _| vectors[(j, 0)] * d[j]);
        let seen = |c: usize| (&rows[c] * &u).norm_squared();
        let Some(add) = (0..rows.len()).filter(|&c| !used[c]).max_by(|&a, &b| seen(a).total_cmp(&seen(b)))
        else {
            return Ok(());
        };
        let mut weakest: Vec<usize> = (0..chosen.len()).collect();
        weakest.sort_by(|&a, &b| seen(chosen[a]).total_cmp(&seen(chosen[b])));
        let gain = rows[add].transpose() * &rows[add];
        let better = weakest.iter().take(5).find_map(|&k| {
            let out = chosen[k];
            let trial = &m + &gain - rows[out].transpose() * &rows[out];
            let (td, tv, tvec) = normalized_eigen(&trial);
            let tc = gram_condition(&tv);
            (tc < cond).then_some((k, trial, td, tv, tvec, tc))
        });
        let Some((k, trial, td, tv, tvec, tc)) = better else { return Ok(()) };
        used[chosen[k]] = false;
        used[add] = true;
        chosen[k] = add;
        (m, d, values, vectors, cond) = (trial, td, tv, tvec, tc);
    }
    let _ = values;
    Ok(())
}

fn invalid(field: &str, reason: String) -> CalibrationError {
    CalibrationError::Invalid { field: field.into(), reason }
}

/// Chooses the poses (see the module documentation). `cancel` is asked at every step.
pub fn select_poses(
    spec: &RobotSpec,
    opts: &SelectOptions,
    cancel: &Cancel,
) -> Result<Selection, CalibrationError> {
    super::solve::check_noise(&opts.noise)?;
    let robot = Robot::new(spec.clone()).map_err(CalibrationError::Robot)?;
    let params = Parameters::nominal(spec);
    let sel = opts.groups.indices();
    if sel.is_empty() {
        return Err(invalid("parameters", "must name at least one parameter group".into()));
    }
    if opts.count == 0 {
        return Err(invalid("count", "must be at least 1".into()));
    }
    if opts.candidates < opts.count {
        return Err(invalid(
            "candidates",
            format!("must be at least count ({}), got {}", opts.count, opts.candidates),
        ));
    }
    let names = ["x", "y", "z", "psi", "theta", "phi"];
    for (k, name) in names.iter().enumerate() {
        let (lo, hi) = (opts.region.min[k], opts.region.max[k]);
        if !lo.is_finite() || !hi.is_finite() || lo > hi {
            return Err(invalid(
                &format!("region.min[{k}]"),
                format!("the region's {name} range [{lo}, {hi}] must be finite with min <= max"),
            ));
        }
    }
    let mut rng = SplitMix(opts.seed);
    let mut poses = Vec::new();
    let mut rows = Vec::new();
    let draws = DRAWS_PER_CANDIDATE * opts.candidates;
    for _ in 0..draws {
        if poses.len() == opts.candidates {
            break;
        }
        if poses.len() % 64 == 0 {
            cancel.check()?;
        }
        let (lo, hi) = (opts.region.min, opts.region.max);
        let pose: Pose = std::array::from_fn(|k| lo[k] + rng.unit() * (hi[k] - lo[k]));
        if !within_limits(&robot, &pose) {
            continue;
        }
        let Some(m) = nominal_measurement(&robot, &pose, &opts.probe) else { continue };
        let Some(r) = whitened_rows(&robot, &params, &m, &opts.noise, &sel) else { continue };
        poses.push(pose);
        rows.push(r);
    }
    if poses.len() < opts.count {
        return Err(CalibrationError::Unreachable {
            field: "region".into(),
            reason: format!(
                "only {} of {draws} random poses of the region keep every limit of the nominal robot; {} are needed: widen the region or move it towards home",
                poses.len(),
                opts.count
            ),
        });
    }
    // Columns scaled to unit mean information per candidate.
    let p = sel.len();
    let scale: Vec<f64> = (0..p)
        .map(|c| {
            let s: f64 = rows.iter().map(|r| r.column(c).norm_squared()).sum::<f64>() / rows.len() as f64;
            if s > 0.0 { 1.0 / s.sqrt() } else { 1.0 }
        })
        .collect();
    let scaled: Vec<DMatrix<f64>> =
        rows.iter().map(|r| DMatrix::from_fn(r.nrows(), p, |i, c| r[(i, c)] * scale[c])).collect();
    let mut info = DMatrix::identity(p, p) * RIDGE;
    let mut used = vec![false; poses.len()];
    let mut chosen = Vec::with_capacity(opts.count);
    for _ in 0..opts.count {
        cancel.check()?;
        let m_inv = info.clone().cholesky().map(|l| l.inverse()).unwrap_or_else(|| DMatrix::identity(p, p));
        let best = (0..poses.len())
            .filter(|&c| !used[c])
            .map(|c| (c, gain(&scaled[c], &m_inv)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(c, _)| c)
            .expect("count <= candidates");
        used[best] = true;
        info += scaled[best].transpose() * &scaled[best];
        chosen.push(best);
    }
    exchange(&rows, &mut chosen, &mut used, cancel)?;
    let (rank, condition) = scaled_condition(&chosen.iter().map(|&c| &rows[c]).collect::<Vec<_>>());
    let (random_rank, random_condition) = scaled_condition(&rows[..opts.count].iter().collect::<Vec<_>>());
    Ok(Selection {
        poses: chosen.iter().map(|&c| poses[c]).collect(),
        condition,
        rank,
        random_condition,
        random_rank,
    })
}
