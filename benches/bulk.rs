//! A long lean evaluate (10,000 random moving samples near home, friction off,
//! `"include": []`, as README's bulk figures): its three steps, parse, compute and encode,
//! on one and two threads (`api::bulk`).
//!
//! Run: `cargo bench --bench bulk`. Figures and machine in README.md ("Speed").

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use hexaslide::api::{Robots, bulk};
use rand::{Rng, SeedableRng, rngs::StdRng};

const SAMPLES: usize = 10_000;

/// The request's text: compact JSON, numbers at full precision, as a CAM script's
/// `json.dumps` writes them.
fn request_text() -> String {
    let mut rng = StdRng::seed_from_u64(7);
    let mut six = |scale: [f64; 6], offset: [f64; 6]| -> String {
        let v: Vec<String> =
            (0..6).map(|i| format!("{:?}", offset[i] + scale[i] * rng.random_range(-1.0..1.0))).collect();
        format!("[{}]", v.join(","))
    };
    let z = 0.930172230640337;
    let samples: Vec<String> = (0..SAMPLES)
        .map(|i| {
            format!(
                "{{\"t\":{:?},\"pose\":{},\"velocity\":{},\"acceleration\":{}}}",
                i as f64 * 1e-3,
                six([0.05, 0.05, 0.03, 0.05, 0.05, 0.05], [0.0, 0.0, z, 0.0, 0.0, 0.0]),
                six([0.1; 6], [0.0; 6]),
                six([1.0; 6], [0.0; 6]),
            )
        })
        .collect();
    format!("{{\"robot\":\"paper\",\"friction\":false,\"include\":[],\"samples\":[{}]}}", samples.join(","))
}

fn steps(c: &mut Criterion) {
    let robots = Robots::default();
    let text = request_text();
    let req = bulk::parse_evaluate(&text, 1).unwrap();
    let resp =
        bulk::evaluate_parallel::<hexaslide::api::ApiError>(&robots, &req, usize::MAX, 1, || Ok(())).unwrap();
    for threads in [1, 2] {
        c.bench_function(&format!("bulk 10k: parse, {threads} threads"), |b| {
            b.iter(|| bulk::parse_evaluate(black_box(&text), threads).unwrap())
        });
        c.bench_function(&format!("bulk 10k: compute, {threads} threads"), |b| {
            b.iter(|| {
                bulk::evaluate_parallel::<hexaslide::api::ApiError>(
                    &robots,
                    black_box(&req),
                    usize::MAX,
                    threads,
                    || Ok(()),
                )
                .unwrap()
            })
        });
        c.bench_function(&format!("bulk 10k: encode, {threads} threads"), |b| {
            b.iter(|| bulk::evaluate_json_pieces(black_box(&resp), threads).unwrap())
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = steps
}
criterion_main!(benches);

// The binary's allocator and options: the steps' memory as the command and the service get it.
hexaslide::jemalloc!();
