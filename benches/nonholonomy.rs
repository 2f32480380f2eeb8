//! Benchmark of the nonholonomy toolkit: growth vector of the 5-trailer system (n = 9) at a point.

use criterion::{criterion_group, criterion_main, Criterion};
use flathand::nonholonomy::catalogue::NTrailer;
use flathand::nonholonomy::filtration::{filtration, FiltrationOptions};
use std::hint::black_box;

fn five_trailer_growth_vector(c: &mut Criterion) {
    let system = NTrailer {
        trailers: 5,
        length: 1.0,
        hitch: 0.8,
    };
    let q = [0.2, -0.1, 0.3, 0.4, 0.1, -0.2, -0.5, -0.3, 0.0];
    let options = FiltrationOptions::default();
    // Sanity: the computed answer (2, 3, …, 9).
    let expected: Vec<usize> = (2..=9).collect();
    assert_eq!(
        filtration(&system, &q, &options).unwrap().growth_vector(),
        expected
    );
    c.bench_function("growth_vector_5_trailer_n9", |b| {
        b.iter(|| filtration(black_box(&system), black_box(&q), &options).unwrap())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = five_trailer_growth_vector
}
criterion_main!(benches);
