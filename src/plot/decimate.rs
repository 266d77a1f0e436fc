//! Per-pixel-column decimation of a series: of the samples that fall in one column of the plot
//! area, only the lowest and the highest are drawn (in time order), which keeps every peak a
//! reader could see at that resolution, and every sample flagged as violating a limit is drawn
//! too, whatever its column, so that no violation is smoothed away.

/// The indices (ascending) of the samples of `t`/`v` to draw on an axis of `columns` pixel
/// columns over [t0, t1]. `keep[k]` forces sample k in. Non-finite values are left out. With at
/// most two samples per column on average nothing is dropped.
pub fn decimate(t: &[f64], v: &[f64], keep: &[bool], t0: f64, t1: f64, columns: usize) -> Vec<usize> {
    let n = t.len().min(v.len());
    let finite = |k: usize| t[k].is_finite() && v[k].is_finite();
    let forced = |k: usize| keep.get(k).copied().unwrap_or(false);
    if n <= 2 * columns.max(1) || !(t1 > t0) {
        return (0..n).filter(|&k| finite(k)).collect();
    }
    let columns = columns.max(1);
    let column = |time: f64| -> usize {
        let c = ((time - t0) / (t1 - t0) * columns as f64).floor();
        c.clamp(0.0, (columns - 1) as f64) as usize
    };
    // Per column: (index of the minimum, index of the maximum).
    let mut extremes: Vec<Option<(usize, usize)>> = vec![None; columns];
    for k in (0..n).filter(|&k| finite(k)) {
        let c = column(t[k]);
        extremes[c] = Some(match extremes[c] {
            None => (k, k),
            Some((lo, hi)) => (if v[k] < v[lo] { k } else { lo }, if v[k] > v[hi] { k } else { hi }),
        });
    }
    let mut out: Vec<usize> = extremes.iter().flatten().flat_map(|&(lo, hi)| [lo, hi]).collect();
    out.extend((0..n).filter(|&k| forced(k) && finite(k)));
    out.sort_unstable();
    out.dedup();
    out
}
