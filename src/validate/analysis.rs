//! The pure pieces of the report: the Pareto front of error against time
//! and the observed order of convergence.

/// Indices of the points not beaten on both coordinates: no other point has
/// `x ≤` and `y ≤` with one of them strictly smaller. Points with a
/// non-finite or non-positive coordinate are left out. Sorted by x.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    let usable = |&(x, y): &(f64, f64)| x.is_finite() && y.is_finite() && x > 0.0 && y > 0.0;
    let mut front: Vec<usize> = (0..points.len())
        .filter(|&i| usable(&points[i]))
        .filter(|&i| {
            let (xi, yi) = points[i];
            !points
                .iter()
                .filter(|p| usable(p))
                .any(|&(xj, yj)| xj <= xi && yj <= yi && (xj < xi || yj < yi))
        })
        .collect();
    front.sort_by(|&a, &b| points[a].0.total_cmp(&points[b].0));
    front
}

/// Least-squares slope of ln(error) against ln(l0) over the pairs
/// `(l0, error)` with both positive and finite: the observed order of
/// convergence (error ∝ l0^p). `None` with fewer than two such pairs or a
/// single spacing.
pub fn convergence_order(runs: &[(f64, f64)]) -> Option<f64> {
    let logs: Vec<(f64, f64)> = runs
        .iter()
        .filter(|(h, e)| h.is_finite() && e.is_finite() && *h > 0.0 && *e > 0.0)
        .map(|(h, e)| (h.ln(), e.ln()))
        .collect();
    if logs.len() < 2 {
        return None;
    }
    let n = logs.len() as f64;
    let (mx, my) = (
        logs.iter().map(|p| p.0).sum::<f64>() / n,
        logs.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxx: f64 = logs.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = logs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_front_keeps_only_unbeaten_points_in_order_of_x() {
        // (time, error): 1 beats 3 on both; 0, 1, 2 trade time for error.
        let points = [
            (10.0, 0.01),
            (1.0, 0.1),
            (3.0, 0.05),
            (2.0, 0.2),
            (5.0, 0.05),
        ];
        assert_eq!(pareto_front(&points), vec![1, 2, 0]);
    }

    #[test]
    fn the_front_skips_unusable_points_and_keeps_ties_out() {
        let points = [(1.0, f64::NAN), (2.0, 0.1), (2.0, 0.1), (0.0, 0.01)];
        // Equal points do not beat each other: both stay.
        assert_eq!(pareto_front(&points), vec![1, 2]);
        assert!(pareto_front(&[]).is_empty());
    }

    #[test]
    fn the_order_of_a_power_law_is_its_exponent() {
        let runs: Vec<(f64, f64)> = [0.008, 0.006, 0.004]
            .iter()
            .map(|&h: &f64| (h, 3.0 * h.powi(2)))
            .collect();
        let p = convergence_order(&runs).unwrap();
        assert!((p - 2.0).abs() < 1e-12, "{p}");
        // An error that grows under refinement has a negative order.
        let growing = [(0.008, 0.05), (0.004, 0.1)];
        assert!((convergence_order(&growing).unwrap() + 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_order_needs_two_usable_spacings() {
        assert_eq!(convergence_order(&[(0.004, 0.1)]), None);
        assert_eq!(convergence_order(&[(0.004, 0.1), (0.004, 0.2)]), None);
        assert_eq!(convergence_order(&[(0.004, 0.1), (0.002, f64::NAN)]), None);
        assert_eq!(convergence_order(&[(0.004, 0.1), (0.002, 0.0)]), None);
    }
}
