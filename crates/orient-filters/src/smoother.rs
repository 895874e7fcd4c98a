//! Offline Rauch–Tung–Striebel smoothing over the [`crate::ekf::Ekf`] for recorded logs.
//!
//! The forward pass runs the EKF ([`Ekf::for_smoothing`]: with the Bayesian heading update the
//! recursion needs) and stores, per sample, what the backward pass needs of the predicted and
//! updated nominal states and error covariances and of the error-state transition matrix
//! ([`StepRecord`]; what the previous record determines is rebuilt from it). The backward pass is the RTS recursion (H. E. Rauch, F. Tung,
//! C. T. Striebel, "Maximum likelihood estimates of linear dynamic systems", AIAA Journal 3(8),
//! 1965) written for the error state (as in the error-state smoothers of J. Solà,
//! arXiv:1711.02508, and of the multiplicative EKF literature):
//!
//! ```text
//! C_k   = P_k|k Φ_kᵀ P_k+1|k⁻¹
//! δx    = x^s_k+1 ⊖ x_k+1|k            (δθ = Log(q^s ⊗ q_pred⁻¹), δb = b^s − b_pred)
//! x^s_k = x_k|k ⊕ C_k δx
//! P^s_k = P_k|k + C_k (P^s_k+1 − P_k+1|k) C_kᵀ
//! ```
//!
//! The smoothed attitude at each sample therefore uses every measurement of the log, before
//! and after it: a heading that the forward filter could only correct slowly after a magnetic
//! disturbance, or a tilt that was wrong while the accelerometer was rejected, is corrected
//! from the future samples.
//!
//! What the smoothed pass cannot estimate itself is learnt first from the whole log
//! ([`EkfSettings::smoother_learns_from_log`]): a first pass of the causal filter
//! ([`Ekf::new`]) estimates the magnetometer's delay and the gyro scale factors, and the pass
//! that is smoothed runs with the values it ended on ([`Ekf::learnt_settings`]: the delay
//! fixed, the rate divided by `1 + s`, each axis weighted by what the log determined of it).
//! On BROAD the scale took the smoothed mean from 1.70° to 1.66° (inclination 0.68° to
//! 0.63°); the smartphones went from 3.399° to 3.393°.

use crate::ekf::{
    Ekf, EkfSettings, Mat6, StepRecord, exp_small, floors, reported_att_cov, sigma_rpy,
    sigma_tilt_heading,
};
use crate::support::uninitialised;
use alloc::vec::Vec;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use orient_core::filter::{Estimate, OrientationFilter};
use orient_core::{ImuSample, Real};

/// Collects the forward pass of an EKF over a log and smooths it.
#[derive(Clone, Debug)]
pub struct RtsSmoother<T: Real> {
    ekf: Ekf<T>,
    records: Vec<StepRecord<T>>,
    forward: Vec<Estimate<T>>,
    acc: Vec<Vector3<T>>,
    /// When the smoother learns from the log ([`EkfSettings::smoother_learns_from_log`]: the
    /// magnetometer delay, the gyro scale factors), the first pass is the causal filter and
    /// the samples and the velocity fixes (with the index of the sample they precede) are
    /// kept: [`Self::finish`] runs the forward pass again with what the first pass ended on
    /// ([`Ekf::learnt_settings`]), so that the whole log is smoothed with the delay and the
    /// scale learnt from the log itself.
    replay: Option<Replay<T>>,
    /// The pass that is smoothed was recorded by [`record_lean`] (for [`smooth`], or the
    /// second pass of [`Self::finish`]): `forward` holds the estimates only where the
    /// backward pass does not write them.
    lean: bool,
}

/// What [`RtsSmoother::finish`] needs to run the forward pass again.
#[derive(Clone, Debug)]
struct Replay<T: Real> {
    samples: Vec<ImuSample<T>>,
    /// Velocity fixes: (index of the sample they precede, time s, earth-frame velocity m/s).
    aids: Vec<(usize, f64, Vector3<T>)>,
}

impl<T: Real> RtsSmoother<T> {
    /// A smoother over an EKF with the given settings.
    pub fn new(settings: EkfSettings) -> Self {
        if !settings.smoother_learns_from_log() {
            return Self::recording(settings);
        }
        Self {
            ekf: Ekf::new(settings),
            replay: Some(Replay {
                samples: Vec::new(),
                aids: Vec::new(),
            }),
            ..Self::recording(settings)
        }
    }

    /// A smoother whose first pass is the one smoothed (nothing learnt from the log first).
    fn recording(settings: EkfSettings) -> Self {
        Self {
            ekf: Ekf::for_smoothing(settings),
            records: Vec::new(),
            forward: Vec::new(),
            acc: Vec::new(),
            replay: None,
            lean: false,
        }
    }

    /// Feeds one sample through the forward filter and returns its (causal) estimate.
    pub fn push(&mut self, sample: &ImuSample<T>) -> Estimate<T> {
        if let Some(r) = self.replay.as_mut() {
            // This pass only learns the delay: [`Self::finish`] records the pass it smooths
            // (and keeps its estimates; this pass's are returned, not kept).
            r.samples.push(*sample);
            return OrientationFilter::update(&mut self.ekf, sample);
        }
        self.record(sample)
    }

    /// [`Self::push`] for a caller that does not want the estimate: the delay-learning pass
    /// only updates the filter's state.
    fn push_quiet(&mut self, sample: &ImuSample<T>) {
        if let Some(r) = self.replay.as_mut() {
            r.samples.push(*sample);
            self.ekf.update_state(sample);
        } else {
            self.lean = true;
            record_lean(&mut self.ekf, sample, &mut self.records, &mut self.forward);
            self.acc.push(sample.acc);
        }
    }

    /// A step of the pass that is smoothed: its record, specific force and estimate are kept.
    fn record(&mut self, sample: &ImuSample<T>) -> Estimate<T> {
        // The record is written where it is kept (not built on the stack and copied).
        self.records.push(StepRecord::default());
        let rec = self.records.last_mut().expect("just pushed");
        let e = self.ekf.update_recorded(sample, rec);
        self.acc.push(sample.acc);
        self.forward.push(e);
        e
    }

    /// Passes a velocity fix to the forward filter ([`Ekf::aid_velocity`]); call it before
    /// the [`Self::push`] of the first sample at or after `t_s`.
    pub fn aid_velocity(&mut self, t_s: f64, v_earth_m_s: Vector3<T>) {
        self.ekf.aid_velocity(t_s, v_earth_m_s);
        if let Some(r) = self.replay.as_mut() {
            // The index of the sample it precedes (records are kept only by the second pass).
            r.aids.push((r.samples.len(), t_s, v_earth_m_s));
        }
    }

    /// The magnetometer delay the forward filter uses now, s (its online estimate when
    /// [`EkfSettings::mag_delay_s`] is NaN; [`Self::finish`] smooths with the final one).
    pub fn mag_delay_s(&self) -> T {
        self.ekf.mag_delay_s()
    }

    /// The gyro scale-factor errors the pass that is smoothed applies, from the first (causal)
    /// pass so far ([`Ekf::learnt_settings`]: its estimate, each axis weighted by what the log
    /// determined of it). `None` when nothing is learnt first or the scale is not estimated.
    pub fn gyro_scale(&self) -> Option<Vector3<T>> {
        (self.replay.is_some() && self.ekf.gyro_scale_estimated())
            .then(|| Vector3::from(self.ekf.learnt_settings().gyro_scale_known).map(T::c))
    }

    /// The forward (causal) estimates so far of the pass that is smoothed (none while the
    /// first of two passes learns the magnetometer delay: [`Self::push`] returns them).
    pub fn forward(&self) -> &[Estimate<T>] {
        &self.forward
    }

    /// Runs the backward pass and returns one smoothed estimate per pushed sample. Flags are
    /// those of the forward pass.
    pub fn finish(mut self) -> Vec<Estimate<T>> {
        if let Some(Replay { samples, aids }) = self.replay.take() {
            let mut again = Self::recording(self.ekf.learnt_settings());
            again.records.reserve(samples.len());
            again.forward.reserve(samples.len());
            again.acc.reserve(samples.len());
            let mut next_aid = aids.iter().peekable();
            for (k, x) in samples.iter().enumerate() {
                while let Some((_, t, v)) = next_aid.next_if(|a| a.0 <= k) {
                    again.aid_velocity(*t, *v);
                }
                // The delay is fixed now, so this records the step (lean, as `smooth` keeps
                // only the smoothed estimates).
                again.push_quiet(x);
            }
            self = again;
        }
        let n = self.records.len();
        let settings = *self.ekf.settings();
        let mut out = self.forward;
        if n == 0 {
            return out;
        }
        if self.lean {
            finish_lean(&self.ekf, &mut out);
        }
        let out_ctx = Output::new(&settings);
        let mut state = Smoothed::at(&self.records[n - 1]);
        for k in (0..n.saturating_sub(1)).rev() {
            let cur = &self.records[k];
            let next = &self.records[k + 1];
            state.step_back(cur, next, &mut out[k], &self.acc[k], &out_ctx);
        }
        out
    }

    /// The forward filter in its current state (the first pass's, when the magnetometer delay
    /// is learnt online), for [`smooth_segmented`] to go on with when a log outgrows memory.
    pub fn into_filter(self) -> Ekf<T> {
        self.ekf
    }
}

/// A step of a recorded pass whose forward estimates are not returned (only the smoothed
/// ones are): its record is pushed onto `records`, and onto `out` its estimate where the
/// backward pass does not write it. A step with a state (`flags.initialised`, exactly when
/// `rec.valid`) gets the uninitialised estimate with its flags, which [`Smoothed::step_back`]
/// overwrites but for the frame and the flags (the last sample's, which the backward pass
/// leaves, is built by [`finish_lean`]); a step without a state gets its forward estimate,
/// which the backward pass keeps.
fn record_lean<T: Real>(
    ekf: &mut Ekf<T>,
    x: &ImuSample<T>,
    records: &mut Vec<StepRecord<T>>,
    out: &mut Vec<Estimate<T>>,
) {
    // The record is written where it is kept (not built on the stack and copied).
    records.push(StepRecord::default());
    let rec = records.last_mut().expect("just pushed");
    let flags = ekf.step_recorded(x, rec);
    debug_assert_eq!(flags.initialised, rec.valid);
    // Built in place (a constant), then replaced in the rare step without a state.
    out.push(uninitialised(ekf.settings().frame, flags));
    if !flags.initialised {
        *out.last_mut().expect("just pushed") = ekf.report(flags);
    }
}

/// The forward estimate of the last sample of a pass recorded by [`record_lean`] (`ekf` in
/// the state after it), which the backward pass keeps.
fn finish_lean<T: Real>(ekf: &Ekf<T>, out: &mut [Estimate<T>]) {
    if let Some(e) = out.last_mut() {
        *e = ekf.report(e.flags);
    }
}

/// What turns a smoothed state into an output estimate: the σ floors and gravity.
struct Output<T: Real> {
    floors: (f64, f64),
    g_up: Vector3<T>,
}

impl<T: Real> Output<T> {
    fn new(settings: &EkfSettings) -> Self {
        Self {
            floors: floors(settings),
            g_up: settings.frame.up::<T>() * T::c(settings.gravity_m_s2),
        }
    }
}

/// The smoothed state of the backward recursion at the sample after the one being smoothed.
#[derive(Clone, Copy, Debug)]
struct Smoothed<T: Real> {
    q: UnitQuaternion<T>,
    b: Vector3<T>,
    p: Mat6<T>,
}

impl<T: Real> Smoothed<T> {
    /// The updated state of the last sample, where the recursion starts.
    fn at(rec: &StepRecord<T>) -> Self {
        Self {
            q: rec.q_upd,
            b: rec.b_upd,
            p: rec.p_upd.to_mat(),
        }
    }

    /// One backward step from the smoothed state at k+1 (`self`, `next` its record) to k
    /// (`cur`), writing the smoothed estimate into `e` (the forward estimate of k, whose flags
    /// stay); `acc` is sample k's specific force.
    fn step_back(
        &mut self,
        cur: &StepRecord<T>,
        next: &StepRecord<T>,
        e: &mut Estimate<T>,
        acc: &Vector3<T>,
        o: &Output<T>,
    ) {
        if !cur.valid {
            return;
        }
        // A new forward chain starts at k+1 (k is the end of the previous one), or the step
        // failed: k keeps its filtered state.
        if !next.valid || next.starts_here || !backward_step(cur, next, self) {
            *self = Self::at(cur);
        }
        if e.flags.initialised {
            let rot = self.q.to_rotation_matrix().into_inner();
            e.q = self.q;
            e.gyro_bias = Some(self.b);
            let reported = reported_att_cov(&self.p, T::c(o.floors.0), T::c(o.floors.1));
            e.sigma_rpy = Some(sigma_rpy(&rot, &reported));
            e.sigma_tilt_heading = Some(sigma_tilt_heading(&reported));
            e.lin_acc_earth = rot * acc - o.g_up;
            e.lin_acc_body = rot.transpose() * e.lin_acc_earth;
        }
    }
}

/// A velocity fix for [`smooth_segmented`]: the index of the sample it precedes, its time
/// (s) and the earth-frame velocity (m/s).
pub type VelocityFix<T> = (usize, f64, Vector3<T>);

/// Random access to the samples of a recorded log, for [`smooth_segmented`] (in the `orient`
/// facade, a temporary file of fixed-size records).
pub trait SampleSource<T: Real> {
    /// The error of a read.
    type Error;
    /// The number of samples.
    fn len(&self) -> usize;
    /// Whether there are no samples.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Replaces `out` with samples `start..start + n`.
    fn read(
        &mut self,
        start: usize,
        n: usize,
        out: &mut Vec<ImuSample<T>>,
    ) -> Result<(), Self::Error>;
}

/// The smoother in bounded memory: the same estimates as [`RtsSmoother`] (bit for bit) for a
/// log of any length, keeping only one segment of `segment` step records and a checkpoint of
/// the filter per segment.
///
/// The forward pass runs once over `src` keeping a copy of the filter at the start of every
/// segment (checkpointing, as in the checkpointed smoothers of adjoint and RTS computations,
/// e.g. A. Griewank, "Achieving logarithmic growth of temporal and spatial complexity in
/// reverse automatic differentiation", Optim. Methods Softw. 1(1), 1992, here with one level
/// of equidistant checkpoints). The backward pass then takes the segments from the last to
/// the first: it runs the forward filter again from the segment's checkpoint, recording its
/// steps, and carries the RTS recursion through them. `settings` must fix the magnetometer
/// delay (a finite [`EkfSettings::mag_delay_s`]: the facade runs the delay-learning pass
/// while it stores the samples). `aids` are the velocity fixes (index of the sample they
/// precede, time s, earth-frame velocity m/s), sorted by index. `emit(start, estimates)`
/// receives each segment's smoothed estimates in order, the segments from the last to the
/// first.
pub fn smooth_segmented<T: Real, S: SampleSource<T>>(
    settings: EkfSettings,
    aids: &[VelocityFix<T>],
    src: &mut S,
    segment: usize,
    mut emit: impl FnMut(usize, &[Estimate<T>]) -> Result<(), S::Error>,
) -> Result<(), S::Error> {
    let n = src.len();
    let seg = segment.max(2);
    if n == 0 {
        return Ok(());
    }
    let apply_aids = |ekf: &mut Ekf<T>, next: &mut usize, k: usize| {
        while let Some((_, t, v)) = aids.get(*next).filter(|a| a.0 <= k) {
            ekf.aid_velocity(*t, *v);
            *next += 1;
        }
    };
    // The forward pass, with a checkpoint at the start of every segment.
    let mut ekf = Ekf::for_smoothing(settings);
    let mut checkpoints = Vec::with_capacity(n.div_ceil(seg));
    let mut buf = Vec::with_capacity(seg);
    let mut next_aid = 0;
    for a in (0..n).step_by(seg) {
        checkpoints.push(ekf.clone());
        src.read(a, seg.min(n - a), &mut buf)?;
        for (i, x) in buf.iter().enumerate() {
            apply_aids(&mut ekf, &mut next_aid, a + i);
            ekf.update_state(x);
        }
    }
    // The backward pass, segment by segment from the last.
    let o = Output::new(&settings);
    let mut records: Vec<StepRecord<T>> = Vec::with_capacity(seg);
    let mut out: Vec<Estimate<T>> = Vec::with_capacity(seg);
    // The record and smoothed state of the first sample of the segment after the current one.
    let mut carry: Option<(StepRecord<T>, Smoothed<T>)> = None;
    while let Some(mut ekf) = checkpoints.pop() {
        let a = checkpoints.len() * seg;
        let m = seg.min(n - a);
        src.read(a, m, &mut buf)?;
        records.clear();
        out.clear();
        let mut next_aid = aids.partition_point(|x| x.0 < a);
        for (i, x) in buf.iter().enumerate() {
            apply_aids(&mut ekf, &mut next_aid, a + i);
            record_lean(&mut ekf, x, &mut records, &mut out);
        }
        let (mut state, last) = match &carry {
            Some((_, s)) => (*s, m),
            None => {
                // The last segment: its last sample keeps its forward estimate.
                finish_lean(&ekf, &mut out);
                (Smoothed::at(&records[m - 1]), m - 1)
            }
        };
        for k in (0..last).rev() {
            let next = if k + 1 < m {
                &records[k + 1]
            } else {
                &carry.as_ref().expect("a later segment").0
            };
            state.step_back(&records[k], next, &mut out[k], &buf[k].acc, &o);
        }
        carry = Some((records[0], state));
        emit(a, &out)?;
    }
    Ok(())
}

/// One RTS step from the smoothed state at k+1 to k, in place: `s` becomes the smoothed state
/// of k. `false` (with `s` garbage) when the predicted covariance cannot be factorised or the
/// result is not finite.
///
/// The products are written out on the column-major arrays, each sum in the order of
/// nalgebra's matrix products (term by term from the first product), so the result is that of
/// `C = Ctᵀ`, `C δ` and `C (P_s − P_pred)` with nalgebra bit for bit, without forming `C` or
/// copying the state.
fn backward_step<T: Real>(cur: &StepRecord<T>, next: &StepRecord<T>, s: &mut Smoothed<T>) -> bool {
    // The record keeps the updated covariance's lower triangle: it is rebuilt in full here.
    let pu = cur.p_upd.to_mat();
    // The transition and the predicted covariance of k+1, rebuilt from k's record.
    let (ptb, pp) = predicted(cur, next, &pu);
    let pu = &pu.data.0; // column-major: pu[j][i] = P_upd(i, j)
    // Φ P_upd with Φ = [[I, Φ_θb], [0, I]]: only the attitude rows change.
    // Column-major, built column by column.
    let ptb = &ptb.data.0; // ptb[k][r] = Φ_θb(r, k)
    let mut ct: [[T; 6]; 6] = core::array::from_fn(|c| {
        let p = &pu[c];
        let row = |r: usize| {
            let mut v = p[r];
            for k in 0..3 {
                v += ptb[k][r] * p[3 + k];
            }
            v
        };
        [row(0), row(1), row(2), p[3], p[4], p[5]]
    });
    // Cᵀ = P_pred⁻¹ Φ P_upd (both covariances symmetric).
    if !solve_spd6(&pp, &mut ct) {
        return false;
    }
    // Column i of Cᵀ is row i of C: c[i][k] = C(i, k).
    let c = &ct;
    let dtheta = log_small(&(s.q * next.q_pred.inverse()));
    // The propagation does not change the bias: the predicted one is k's updated one.
    let db = s.b - cur.b_upd;
    let d = [dtheta.x, dtheta.y, dtheta.z, db.x, db.y, db.z];
    let mut dx = [T::zero(); 6];
    for (x, ci) in dx.iter_mut().zip(c) {
        let mut v = ci[0] * d[0];
        for k in 1..6 {
            v += ci[k] * d[k];
        }
        *x = v;
    }
    let dq = exp_small(&Vector3::new(dx[0], dx[1], dx[2]));
    s.q = dq * cur.q_upd;
    s.b = cur.b_upd + Vector3::new(dx[3], dx[4], dx[5]);
    // E = C (P_s − P_pred), row-major: e[i][j] = E(i, j).
    let pp = &pp.data.0;
    let ps = &mut s.p.data.0;
    let mut m = [[T::zero(); 6]; 6];
    for j in 0..6 {
        for k in 0..6 {
            m[j][k] = ps[j][k] - pp[j][k];
        }
    }
    let mut e = [[T::zero(); 6]; 6];
    for (ei, ci) in e.iter_mut().zip(c) {
        for (eij, mj) in ei.iter_mut().zip(&m) {
            let mut v = ci[0] * mj[0];
            for k in 1..6 {
                v += ci[k] * mj[k];
            }
            *eij = v;
        }
    }
    // P_upd + C (P_s − P_pred) Cᵀ, the symmetric result from its upper triangle.
    let mut finite = dx.iter().fold(true, |f, x| f & x.is_finite());
    for col in 0..6 {
        for row in 0..=col {
            let mut v = T::zero();
            for k in 0..6 {
                v += e[row][k] * c[col][k];
            }
            let v = pu[col][row] + v;
            finite &= v.is_finite();
            ps[col][row] = v;
            ps[row][col] = v;
        }
    }
    finite
}

/// The block `Φ_θb` of the transition from step k (`cur`, `pu` its updated covariance in
/// full) to k+1 (`next`) and the predicted covariance of k+1, as the filter computed them:
/// after a propagation `Φ_θb = −M`, `M = R Δt` with `R` the rotation matrix of k's updated
/// attitude computed as the filter's `finish` computes it, and `P_pred` the filter's
/// propagation of `pu` with `M` and the step's noise terms (the same operations on the same
/// values, so the same result bit for bit); when the step left the state unchanged, zero and
/// `pu`.
#[inline(always)]
fn predicted<T: Real>(
    cur: &StepRecord<T>,
    next: &StepRecord<T>,
    pu: &Mat6<T>,
) -> (Matrix3<T>, Mat6<T>) {
    let mut pp = *pu;
    if next.propagated {
        let m = cur.q_upd.to_rotation_matrix().into_inner() * next.dt;
        Ekf::propagate_cov(&mut pp, &m, next.q_theta, next.q_bias);
        (-m, pp)
    } else {
        (Matrix3::zeros(), pp)
    }
}

/// Solves `A X = B` in place (`b`, column-major as nalgebra's storage: `b[j][i] = B(i, j)`,
/// becomes `X`) for a symmetric positive definite 6×6 `A`, of
/// which only the lower triangle is read: the Cholesky factorisation `A = L Lᵀ` column by
/// column (the gaxpy form), then per column of `B` the forward substitution `L Y = B` and the
/// back substitution `Lᵀ X = Y` (G. H. Golub, C. F. Van Loan, *Matrix Computations*, 4th ed.,
/// 2013, § 4.2 and § 3.1). `false` (with `b` garbage) when `A` is not positive definite: a
/// pivot not above zero, or NaN.
///
/// The operations are those of nalgebra's `Cholesky::new` and `Cholesky::solve` in the same
/// order (every sum term by term from the same start, divisions by the diagonal), so the
/// result is the same bit for bit, with the sizes fixed at compile time instead of the
/// generic views and iterators.
#[inline(always)]
#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(d > 0)` is meant: NaN fails
fn solve_spd6<T: Real>(a: &Mat6<T>, b: &mut [[T; 6]; 6]) -> bool {
    let a = &a.data.0; // column-major: a[j][i] = A(i, j)
    // l[j][i] = L(i, j), i ≥ j.
    let mut l = [[T::zero(); 6]; 6];
    for j in 0..6 {
        for i in j..6 {
            let mut v = a[j][i];
            for lk in &l[..j] {
                v -= lk[j] * lk[i];
            }
            l[j][i] = v;
        }
        let d = l[j][j];
        // nalgebra's test: not zero, and a square root (`d ≥ 0`; NaN fails).
        if !(d > T::zero()) {
            return false;
        }
        let d = d.sqrt();
        l[j][j] = d;
        for x in &mut l[j][j + 1..] {
            *x /= d;
        }
    }
    for col in b.iter_mut() {
        // L y = b, y in place.
        for r in 0..6 {
            let mut v = col[r];
            for i in 0..r {
                v -= l[i][r] * col[i];
            }
            col[r] = v / l[r][r];
        }
        // Lᵀ x = y: the dot product of the rows below starts from zero as nalgebra's does
        // (`0 + p` is not `p` for p = −0).
        for r in (0..6).rev() {
            let mut dot = T::zero();
            for k in r + 1..6 {
                dot += l[r][k] * col[k];
            }
            col[r] = (col[r] - dot) / l[r][r];
        }
    }
    true
}

/// `Log(q)`, the rotation vector of a unit quaternion: for the small rotations between the
/// smoothed and the predicted attitude (`|v| < 0.01 |w|`) the series
/// `2 v/w (1 − t²/3 + t⁴/5)`, `t = |v|/|w|` (truncation below `t⁶/7 < 2·10⁻¹³`), without
/// trigonometric calls; otherwise the exact logarithm.
fn log_small<T: Real>(q: &UnitQuaternion<T>) -> Vector3<T> {
    let (w, v) = (q.w, q.imag());
    let (w, v) = if w < T::zero() { (-w, -v) } else { (w, v) };
    let n2 = v.norm_squared();
    if n2 < T::c(1e-4) * w * w {
        let t2 = n2 / (w * w);
        v * (T::c(2.0) / w * (T::one() - t2 / T::c(3.0) + t2 * t2 / T::c(5.0)))
    } else {
        q.scaled_axis()
    }
}

/// Smooths a whole recorded log: forward EKF, then the RTS backward pass. The same estimates
/// as [`RtsSmoother`]'s `push` and `finish`; with the magnetometer delay learnt online, the
/// pass that learns it runs over `samples` themselves (the smoother would copy them to run
/// the recorded pass again).
pub fn smooth<T: Real>(settings: EkfSettings, samples: &[ImuSample<T>]) -> Vec<Estimate<T>> {
    let mut settings = settings;
    if settings.smoother_learns_from_log() {
        // [`RtsSmoother::finish`]'s replay: the first (causal) pass only updates the state,
        // the recorded one has the delay and the scale it ended on.
        let mut first = Ekf::<T>::new(settings);
        for x in samples {
            first.update_state(x);
        }
        settings = first.learnt_settings();
    }
    let mut s = RtsSmoother::recording(settings);
    s.records.reserve(samples.len());
    s.forward.reserve(samples.len());
    s.acc.reserve(samples.len());
    for x in samples {
        s.push_quiet(x);
    }
    s.finish()
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::ekf::SymMat6;
    use crate::ekf::tests::{Rng, Sim, errors, scale_log};

    impl<T: Real> SampleSource<T> for &[ImuSample<T>] {
        type Error = ();
        fn len(&self) -> usize {
            <[ImuSample<T>]>::len(self)
        }
        fn read(&mut self, start: usize, n: usize, out: &mut Vec<ImuSample<T>>) -> Result<(), ()> {
            out.clear();
            out.extend_from_slice(&self[start..start + n]);
            Ok(())
        }
    }

    /// A log with motion, a magnetic disturbance, a time gap (a new forward chain) and
    /// velocity fixes.
    fn segment_log() -> (Vec<ImuSample<f64>>, Vec<VelocityFix<f64>>) {
        let dt = 0.01;
        let mut sim = Sim::new(31, dt);
        let mut samples = Vec::new();
        for k in 0..3000 {
            let t = k as f64 * dt;
            let w = Vector3::new(0.7 * (0.8 * t).sin(), 0.5 * (0.3 * t).cos(), 0.4);
            let a = Vector3::new((2.0 * t).sin(), (1.5 * t).cos(), 0.3);
            let d = if (12.0..16.0).contains(&t) {
                Vector3::new(10.0, -5.0, 8.0)
            } else {
                Vector3::zeros()
            };
            let mut x = sim.step::<f64>(w, a, d);
            if k >= 2000 {
                x.t_s += 5.0;
            }
            samples.push(x);
        }
        let aids = (0..3000)
            .step_by(97)
            .map(|k| {
                let t = samples[k].t_s;
                (
                    k,
                    t,
                    Vector3::new((0.5 * t).sin(), (0.3 * t).cos(), 0.1 * t.sin()),
                )
            })
            .collect();
        (samples, aids)
    }

    fn in_memory(
        settings: EkfSettings,
        samples: &[ImuSample<f64>],
        aids: &[VelocityFix<f64>],
    ) -> Vec<Estimate<f64>> {
        let mut s = RtsSmoother::new(settings);
        let mut next = aids.iter().peekable();
        for (k, x) in samples.iter().enumerate() {
            while let Some((_, t, v)) = next.next_if(|a| a.0 <= k) {
                s.aid_velocity(*t, *v);
            }
            s.push(x);
        }
        s.finish()
    }

    fn segmented(
        settings: EkfSettings,
        samples: &[ImuSample<f64>],
        aids: &[VelocityFix<f64>],
        seg: usize,
    ) -> Vec<Estimate<f64>> {
        let mut out = alloc::vec![None; samples.len()];
        let mut src: &[ImuSample<f64>] = samples;
        smooth_segmented(settings, aids, &mut src, seg, |a, e| {
            for (i, x) in e.iter().enumerate() {
                assert!(out[a + i].is_none(), "sample {} emitted twice", a + i);
                out[a + i] = Some(*x);
            }
            Ok(())
        })
        .unwrap();
        out.into_iter().map(|e| e.expect("every sample")).collect()
    }

    #[test]
    fn segmented_equals_in_memory_bit_for_bit() {
        let (samples, aids) = segment_log();
        // A fixed delay and no scale estimate: nothing is learnt first, one recorded pass in
        // memory.
        let fixed = EkfSettings {
            mag_delay_s: 0.01,
            gyro_scale_init: 0.0,
            ..Default::default()
        };
        assert!(!fixed.smoother_learns_from_log());
        let want = in_memory(fixed, &samples, &aids);
        for seg in [2, 7, 256, 1000, 2999, 3000, 10_000] {
            assert_eq!(
                segmented(fixed, &samples, &aids, seg),
                want,
                "segment {seg}"
            );
        }
        // The delay and the gyro scale learnt by a first, causal pass (the delay alone, the
        // scale alone, both): the segmented smoother gets what that pass ended on (and the
        // velocity fixes of the in-memory smoother's first pass are replayed before the
        // samples they preceded).
        let scale_only = EkfSettings {
            mag_delay_s: 0.01,
            ..Default::default()
        };
        let delay_only = EkfSettings {
            gyro_scale_init: 0.0,
            ..Default::default()
        };
        for online in [EkfSettings::default(), scale_only, delay_only] {
            assert!(online.smoother_learns_from_log());
            let want = in_memory(online, &samples, &aids);
            let mut first = Ekf::<f64>::new(online);
            let mut next = aids.iter().peekable();
            for (k, x) in samples.iter().enumerate() {
                while let Some((_, t, v)) = next.next_if(|a| a.0 <= k) {
                    first.aid_velocity(*t, *v);
                }
                first.update(x);
            }
            let learnt = first.learnt_settings();
            assert!(learnt.mag_delay_s.is_finite());
            let scale_learnt = learnt.gyro_scale_known.iter().any(|v| *v != 0.0);
            assert_eq!(scale_learnt, online.gyro_scale_init > 0.0);
            assert_eq!(segmented(learnt, &samples, &aids, 500), want);
            assert!(segmented(learnt, &[], &aids[..0], 500).is_empty());
        }
        // `smooth` (whose learning pass only updates the state) is `push` and `finish`.
        for settings in [fixed, scale_only, delay_only, EkfSettings::default()] {
            assert_eq!(
                smooth(settings, &samples),
                in_memory(settings, &samples, &[])
            );
        }
    }

    fn smoother_beats_filter<T: Real>(acc_amp: f64) {
        let dt = 0.01;
        let mut sim = Sim::new(21, dt);
        let mut rng = Rng::new(22);
        sim.q = UnitQuaternion::from_scaled_axis(rng.vec3(1.0));
        sim.bias = rng.vec3(0.5f64.to_radians());
        sim.gyr_noise = 0.05f64.to_radians();
        sim.acc_noise = 0.02;
        sim.mag_noise = 0.5;
        let mut samples = Vec::new();
        let mut truth = Vec::new();
        for k in 0..6000 {
            let t = k as f64 * dt;
            let w = Vector3::new(0.8 * (0.9 * t).sin(), 0.6 * (0.4 * t).cos(), 0.5);
            // Linear accelerations (`acc_amp` m/s² per axis) and a magnetic disturbance in
            // the middle.
            let a = Vector3::new((3.0 * t).sin(), (2.0 * t).cos(), 0.5 * (5.0 * t).sin()) * acc_amp;
            let d = if (25.0..35.0).contains(&t) {
                Vector3::new(15.0, 5.0, -10.0)
            } else {
                Vector3::zeros()
            };
            samples.push(sim.step::<T>(w, a, d));
            truth.push(sim.q);
        }
        let settings = EkfSettings::default();
        let mut f = Ekf::<T>::new(settings);
        let forward: Vec<_> = samples.iter().map(|s| f.update(s)).collect();
        // The smoother's own defaults, as `orient fuse --smooth` runs it, and the causal ones.
        let smoothed = smooth(EkfSettings::offline_with_frame(settings.frame), &samples);
        let smoothed_causal = smooth(settings, &samples);
        assert_eq!(smoothed.len(), samples.len());
        let rms = |est: &[Estimate<T>]| {
            let (mut h, mut i) = (0.0, 0.0);
            for (e, q) in est.iter().zip(&truth).skip(300) {
                let (eh, ei) = errors(&e.q, q);
                h += eh * eh;
                i += ei * ei;
            }
            let n = (est.len() - 300) as f64;
            ((h / n).sqrt().to_degrees(), (i / n).sqrt().to_degrees())
        };
        let (fh, fi) = rms(&forward);
        let (sh, si) = rms(&smoothed);
        let (ch, ci) = rms(&smoothed_causal);
        assert!(
            ci < fi && ch < fh,
            "amp {acc_amp}: forward {fh:.3}/{fi:.3}°, smoothed with the causal settings {ch:.3}/{ci:.3}°"
        );

        assert!(
            si < fi && sh < fh,
            "amp {acc_amp}: forward {fh:.3}/{fi:.3}°, smoothed {sh:.3}/{si:.3}°"
        );
        assert!(
            smoothed
                .iter()
                .all(|e| e.q.coords.iter().all(|x| x.is_finite()))
        );
        // The smoothed uncertainty is never larger than the filtered one.
        let sf = forward[3000].sigma_rpy.unwrap();
        let ss = smoothed[3000].sigma_rpy.unwrap();
        assert!(ss.x <= sf.x * T::c(1.0001) && ss.z <= sf.z * T::c(1.0001));
    }

    /// The smoother applies the gyro scale its causal first pass learnt
    /// ([`EkfSettings::gyro_scale_known`]): with scale errors of 0.8 / −0.5 / 0.4 % and
    /// rotations that change direction, the smoothed attitude is better than the smoother's
    /// without the scale. The scale it applies is the causal filter's final estimate (0.74 /
    /// −0.40 / 0.39 %), each axis weighted by what the log determined of it
    /// ([`Ekf::learnt_settings`]): measured 0.69 / −0.35 / 0.36 %, heading 0.08° against 0.85°
    /// without the scale, inclination 0.08° against 0.75°.
    #[test]
    fn smoother_uses_the_learnt_gyro_scale() {
        let scale = Vector3::new(0.008, -0.005, 0.004);
        let (samples, truth) = scale_log::<f64>(scale);
        let rms = |est: &[Estimate<f64>]| {
            let (mut h, mut i) = (0.0, 0.0);
            for (e, q) in est.iter().zip(&truth) {
                let (eh, ei) = errors(&e.q, q);
                h += eh * eh;
                i += ei * ei;
            }
            let n = est.len() as f64;
            ((h / n).sqrt().to_degrees(), (i / n).sqrt().to_degrees())
        };
        let offline = EkfSettings::offline_with_frame(EkfSettings::default().frame);
        let without = EkfSettings {
            gyro_scale_init: 0.0,
            ..offline
        };
        let (h, i) = rms(&smooth(offline, &samples));
        let (h0, i0) = rms(&smooth(without, &samples));
        let mut first = Ekf::<f64>::new(offline);
        for x in &samples {
            first.update_state(x);
        }
        let known = first.learnt_settings().gyro_scale_known;
        std::println!(
            "smoothed with the learnt scale {:.3} / {:.3} / {:.3} %: heading {h:.3}°, \
             inclination {i:.3}° (without: {h0:.3}°, {i0:.3}°)",
            known[0] * 100.0,
            known[1] * 100.0,
            known[2] * 100.0
        );
        for k in 0..3 {
            let r = known[k] / scale[k];
            assert!((0.6..1.1).contains(&r), "{known:?}");
        }
        assert!(i < 0.5 * i0 && h < 0.5 * h0, "{h} {i} / {h0} {i0}");
    }

    #[test]
    fn smoother_beats_filter_f64() {
        for amp in [0.1, 1.0] {
            smoother_beats_filter::<f64>(amp);
        }
    }

    #[test]
    fn smoother_beats_filter_f32() {
        smoother_beats_filter::<f32>(1.0);
    }

    #[test]
    fn log_small_matches_scaled_axis() {
        let mut rng = Rng::new(3);
        for scale in [1e-8, 1e-4, 5e-3, 0.05, 2.0] {
            for _ in 0..200 {
                let v = rng.vec3(scale);
                for q in [
                    UnitQuaternion::from_scaled_axis(v),
                    // The same rotation with the opposite sign of the quaternion.
                    UnitQuaternion::new_unchecked(
                        -UnitQuaternion::from_scaled_axis(v).into_inner(),
                    ),
                ] {
                    let err = (log_small(&q) - q.scaled_axis()).norm();
                    assert!(err < 1e-12, "scale {scale}: {err}");
                }
            }
        }
    }

    #[test]
    fn solve_spd6_is_nalgebras_cholesky_solve_bit_for_bit() {
        let mut rng = Rng::new(5);
        for scale in [1e-12, 1e-6, 1.0, 1e3] {
            for _ in 0..200 {
                // A Gram matrix plus a small diagonal: symmetric positive definite, with
                // correlations; exact zeros in one row and column as after a heading reset.
                let mut g = Mat6::<f64>::zeros();
                for v in g.iter_mut() {
                    *v = rng.normal();
                }
                let mut a = (g * g.transpose() + Mat6::identity() * 1e-3) * scale;
                if rng.normal() > 0.0 {
                    for j in 0..6 {
                        a[(2, j)] = 0.0;
                        a[(j, 2)] = 0.0;
                    }
                    a[(2, 2)] = scale;
                }
                let mut b = Mat6::<f64>::zeros();
                for v in b.iter_mut() {
                    *v = rng.normal() * scale;
                }
                let want = a.cholesky().expect("positive definite").solve(&b);
                let mut x = b;
                assert!(solve_spd6(&a, &mut x.data.0));
                let bits = |m: &Mat6<f64>| m.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&x), bits(&want));
            }
        }
        // Not positive definite, zero, and NaN pivots fail as nalgebra's factorisation does.
        let mut a = Mat6::<f64>::identity();
        a[(4, 4)] = -1.0;
        assert!(a.cholesky().is_none() && !solve_spd6(&a, &mut Mat6::identity().data.0));
        a[(4, 4)] = 0.0;
        assert!(a.cholesky().is_none() && !solve_spd6(&a, &mut Mat6::identity().data.0));
        a[(4, 4)] = f64::NAN;
        assert!(a.cholesky().is_none() && !solve_spd6(&a, &mut Mat6::identity().data.0));
        a[(4, 4)] = 1.0;
        a[(5, 4)] = 1.0;
        a[(4, 5)] = 1.0;
        assert!(a.cholesky().is_none() && !solve_spd6(&a, &mut Mat6::identity().data.0));
    }

    /// The smallest eigenvalue of `P⁻ − P⁺` of one step (`r`, after `prev`), relative to the
    /// largest variance.
    fn min_shrink(prev: &StepRecord<f64>, r: &StepRecord<f64>) -> f64 {
        let (_, p_pred) = predicted(prev, r, &prev.p_upd.to_mat());
        let d = p_pred - r.p_upd.to_mat();
        d.symmetric_eigen().eigenvalues.min() / p_pred.diagonal().max()
    }

    /// A log with a tilted, turning sensor (so that the heading is correlated with the tilt
    /// and the bias), linear accelerations and a noisy field.
    fn turning_log() -> Vec<ImuSample<f64>> {
        let dt = 0.01;
        let mut sim = Sim::new(41, dt);
        let mut rng = Rng::new(42);
        sim.q = UnitQuaternion::from_scaled_axis(rng.vec3(0.8));
        sim.bias = rng.vec3(0.4f64.to_radians());
        sim.gyr_noise = 0.05f64.to_radians();
        sim.acc_noise = 0.05;
        sim.mag_noise = 1.0;
        (0..4000)
            .map(|k| {
                let t = k as f64 * dt;
                let w = Vector3::new(0.5 * (0.7 * t).sin(), 0.4 * (0.5 * t).cos(), 0.6);
                let a = Vector3::new((2.5 * t).sin(), (1.7 * t).cos(), 0.3 * (4.0 * t).sin());
                sim.step::<f64>(w, a, Vector3::zeros())
            })
            .collect()
    }

    #[test]
    fn smoothing_pass_is_bayesian_and_never_widens_the_forward_covariance() {
        let samples = turning_log();
        let settings = EkfSettings {
            mag_delay_s: 0.0,
            ..Default::default()
        };
        // The causal filter's heading-only gain widens the covariance in some direction (the
        // reason the smoother does not use it).
        // The start (one low-pass time constant) keeps the tilt variance at a floor.
        // (Without the causal filter's gyro scale estimate, whose covariance blocks the records
        // do not carry: `min_shrink` rebuilds the predicted covariance from the 6×6 alone.)
        const START: usize = 200;
        let mut causal = Ekf::<f64>::new(EkfSettings {
            gyro_scale_init: 0.0,
            ..settings
        });
        let mut widened = 0;
        let mut prev = StepRecord::default();
        for (k, x) in samples.iter().enumerate() {
            let mut r = StepRecord::default();
            causal.update_recorded(x, &mut r);
            if r.valid && !r.starts_here && k >= START && min_shrink(&prev, &r) < -1e-9 {
                widened += 1;
            }
            prev = r;
        }
        assert!(
            widened > samples.len() / 2,
            "{widened} of {}",
            samples.len()
        );
        // The smoother's forward pass: every step shrinks the covariance (P⁺ ≤ P⁻).
        let mut f = Ekf::<f64>::for_smoothing(settings);
        let mut forward = Vec::new();
        let mut bad = Vec::new();
        let mut prev = StepRecord::default();
        for (k, x) in samples.iter().enumerate() {
            let mut r = StepRecord::default();
            forward.push(f.update_recorded(x, &mut r));
            if r.valid && !r.starts_here && k >= START {
                let m = min_shrink(&prev, &r);
                if m < -1e-9 {
                    bad.push((k, m));
                }
            }
            prev = r;
        }
        assert!(
            bad.is_empty(),
            "P⁺ exceeds P⁻ at {} samples: {:?}",
            bad.len(),
            &bad[..bad.len().min(5)]
        );
        // So the smoothed σ never exceed the forward ones (up to rounding).
        let smoothed = smooth(settings, &samples);
        for (k, (e, s)) in forward.iter().zip(&smoothed).enumerate() {
            let (Some(a), Some(b)) = (e.sigma_tilt_heading, s.sigma_tilt_heading) else {
                continue;
            };
            assert!(
                b.x <= a.x * (1.0 + 1e-6) + 1e-12,
                "sample {k}: tilt σ {} > {}",
                b.x,
                a.x
            );
            assert!(
                b.y <= a.y * (1.0 + 1e-6) + 1e-12,
                "sample {k}: heading σ {} > {}",
                b.y,
                a.y
            );
        }
    }

    /// The records keep only the lower triangles of the covariances: the filter's covariance
    /// is exactly symmetric after every step (both filters, with gaps, restarts, a magnetic
    /// disturbance and velocity fixes), so the rebuilt matrix is the filter's bit for bit.
    #[test]
    fn covariance_stays_exactly_symmetric() {
        let bits = |m: &Mat6<f64>| m.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        let (log, aids) = segment_log();
        for settings in [
            EkfSettings::default(),
            EkfSettings::offline_with_frame(EkfSettings::default().frame),
        ] {
            for (samples, aids) in [(&log[..], &aids[..]), (&turning_log()[..], &[][..])] {
                for smoothing in [false, true] {
                    let mut f = if smoothing {
                        Ekf::<f64>::for_smoothing(settings)
                    } else {
                        Ekf::<f64>::new(settings)
                    };
                    let mut next = aids.iter().peekable();
                    for (k, x) in samples.iter().enumerate() {
                        while let Some((_, t, v)) = next.next_if(|a| a.0 <= k) {
                            f.aid_velocity(*t, *v);
                        }
                        let mut r = StepRecord::default();
                        f.update_recorded(x, &mut r);
                        let p = &f.covariance();
                        assert_eq!(bits(p), bits(&p.transpose()), "sample {k}");
                        assert_eq!(bits(&r.p_upd.to_mat()), bits(p), "sample {k}");
                    }
                }
            }
        }
    }

    /// The size the [`StepRecord`] documentation gives (the tests' check field aside).
    #[test]
    fn step_record_size() {
        assert_eq!(
            core::mem::size_of::<StepRecord<f64>>() - core::mem::size_of::<SymMat6<f64>>(),
            288
        );
    }

    /// A log through every path of a step: a start in motion (the tilt floor, then the
    /// heading reset), rejected samples, a repeated time stamp, the clock going back, short
    /// gaps (propagated), a long gap (the attitude re-initialised), gyro saturation and
    /// accelerometer glitches.
    fn every_path_log() -> Vec<ImuSample<f64>> {
        let dt = 0.01;
        let mut sim = Sim::new(51, dt);
        sim.gyr_noise = 0.05f64.to_radians();
        sim.acc_noise = 0.05;
        sim.mag_noise = 0.5;
        let mut out = Vec::new();
        let mut shift = 0.0;
        for k in 0..3000 {
            let t = k as f64 * dt;
            let burst = if (900..960).contains(&k) { 3.0 } else { 0.0 };
            let w = Vector3::new(0.6 * (0.7 * t).sin() + burst, 0.4 * (0.5 * t).cos(), 0.5);
            // Moving at the start.
            let a = Vector3::new((2.5 * t).sin(), (1.7 * t).cos(), 0.3)
                * if k < 100 { 6.0 } else { 1.0 };
            let mut x = sim.step::<f64>(w, a, Vector3::zeros());
            match k {
                1000 | 1200 => shift += 0.3,
                2000 => shift += 60.0,
                _ => {}
            }
            x.t_s += shift;
            match k {
                300 => x.gyr.x = f64::NAN,
                301 => x.acc.y = f64::INFINITY,
                800 => x.acc *= 100.0,
                _ => {}
            }
            out.push(x);
            if k == 400 || k == 1800 {
                out.push(x); // the same time stamp again
            }
            if k == 500 {
                let mut back = x;
                back.t_s -= 0.05; // the clock goes back
                out.push(back);
            }
        }
        out
    }

    /// What the records do not store (the predicted bias and covariance, `Φ_θb`) is rebuilt
    /// from the previous record as the filter computed it, bit for bit, on every path.
    #[test]
    fn predicted_state_is_rebuilt_bit_for_bit() {
        let bits = |m: &Mat6<f64>| m.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        let vbits = |v: &Vector3<f64>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let (log, aids) = segment_log();
        let saturating = EkfSettings {
            gyro_range_dps: 100.0,
            ..EkfSettings::default()
        };
        for settings in [
            EkfSettings::default(),
            EkfSettings::offline_with_frame(EkfSettings::default().frame),
            saturating,
        ] {
            for (samples, aids) in [(&log[..], &aids[..]), (&every_path_log()[..], &[][..])] {
                for smoothing in [false, true] {
                    // The rebuild holds for the smoothing filter's records, and for the causal
                    // filter's without its gyro scale estimate (whose covariance blocks change
                    // the 6×6 in the propagation and are not recorded).
                    let mut f = if smoothing {
                        Ekf::<f64>::for_smoothing(settings)
                    } else {
                        Ekf::<f64>::new(EkfSettings {
                            gyro_scale_init: 0.0,
                            ..settings
                        })
                    };
                    let mut next = aids.iter().peekable();
                    let mut prev = StepRecord::default();
                    let (mut propagated, mut unchanged, mut starts) = (0, 0, 0);
                    for (k, x) in samples.iter().enumerate() {
                        while let Some((_, t, v)) = next.next_if(|a| a.0 <= k) {
                            f.aid_velocity(*t, *v);
                        }
                        let bias_before = f.gyro_bias();
                        let mut r = StepRecord::default();
                        f.update_recorded(x, &mut r);
                        if r.valid && r.starts_here {
                            starts += 1;
                        } else if r.valid {
                            assert!(prev.valid, "sample {k}");
                            assert_eq!(vbits(&bias_before), vbits(&prev.b_upd), "sample {k}");
                            let (_, p_pred) = predicted(&prev, &r, &prev.p_upd.to_mat());
                            assert_eq!(bits(&p_pred), bits(&r.p_pred_check.to_mat()), "sample {k}");
                            if r.propagated {
                                propagated += 1;
                            } else {
                                assert_eq!(r.q_pred, prev.q_upd, "sample {k}");
                                unchanged += 1;
                            }
                        }
                        prev = r;
                    }
                    assert!(propagated > 2000 && starts >= 1, "{propagated} {starts}");
                    if samples.len() > 3000 {
                        // The every-path log: its rejected samples and time stamps.
                        assert!(unchanged >= 5 && starts >= 2, "{unchanged} {starts}");
                    }
                }
            }
        }
    }

    #[test]
    fn smoother_handles_empty_and_garbage() {
        assert!(smooth::<f64>(EkfSettings::default(), &[]).is_empty());
        let mut s = ImuSample::new(0.0, Vector3::zeros(), Vector3::new(f64::NAN, 0.0, 0.0));
        let mut log = alloc::vec![s];
        for k in 1..200 {
            s.t_s = k as f64 * 0.01;
            s.acc = Vector3::new(0.0, 0.0, -9.81);
            if k == 50 {
                s.t_s += 5.0; // gap
            }
            log.push(s);
        }
        let out = smooth(EkfSettings::default(), &log);
        assert_eq!(out.len(), log.len());
        assert!(!out[0].flags.initialised);
        assert!(out.iter().all(|e| e.q.coords.iter().all(|x| x.is_finite())));
    }
}
