//! The multi-column banded solve gives, column by column, exactly the single-column solve.

use needlers_core::needle::BandedSym;

use crate::random_support::Rng;

#[test]
fn row_major_multi_column_solve_equals_single_solves_bit_for_bit() {
    let (n, bw, m) = (40, 5, 7);
    let mut rng = Rng(0xfeed_beef_0123_4567);
    let mut a = BandedSym::zeros(n, bw);
    for i in 0..n {
        a.add(i, i, 4.0 * bw as f64).unwrap();
        for j in i.saturating_sub(bw)..i {
            a.add(i, j, rng.next()).unwrap();
        }
    }
    a.factorize().unwrap();
    // Columns like constraint rows: zero up to some row, then random.
    let mut columns: Vec<Vec<f64>> = Vec::new();
    for c in 0..m {
        let first = (c * 6) % n;
        columns.push(
            (0..n)
                .map(|i| if i < first { 0.0 } else { rng.next() })
                .collect(),
        );
    }
    let mut rows = vec![0.0; n * m];
    for (c, col) in columns.iter().enumerate() {
        for (i, &v) in col.iter().enumerate() {
            rows[i * m + c] = v;
        }
    }
    a.solve_rows_in_place(&mut rows, m).unwrap();
    for (c, col) in columns.iter_mut().enumerate() {
        a.solve_in_place(col).unwrap();
        for (i, &v) in col.iter().enumerate() {
            assert_eq!(rows[i * m + c].to_bits(), v.to_bits(), "row {i} column {c}");
        }
    }
    assert!(a.solve_rows_in_place(&mut rows[1..], m).is_err());
}
