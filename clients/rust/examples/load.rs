//! A small, bounded gRPC load generator for a HexaSlide server on this machine: `CONC`
//! concurrent callers send one-sample Evaluate requests for `SECONDS` (at most 60), then it
//! prints the rate and the latency percentiles, and times one `SAMPLES`-sample Evaluate round
//! trip and a ten-waypoint Plan (and PlanStream) round trip of about 10,000 samples.
//!
//! ```sh
//! cargo run --release -- serve &
//! cargo run --release -p hexaslide-client --example load -- http://127.0.0.1:50051 64 10 10000
//! # the same at a fixed offered rate of 15,000 requests/s (latency from each request's
//! # scheduled start, so a stall is not hidden by the callers waiting):
//! cargo run --release -p hexaslide-client --example load -- http://127.0.0.1:50051 64 10 10000 15000
//! ```
//!
//! Arguments: URL, CONC callers, SECONDS, SAMPLES of the long request, and RATE (requests/s
//! over all callers; 0 or absent: each caller sends as fast as answers come back).

use std::time::{Duration, Instant};

use hexaslide_client::{Client, pb};

#[tokio::main]
async fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let url = args.get(1).cloned().unwrap_or_else(|| "http://127.0.0.1:50051".into());
    let concurrency: usize = args.get(2).map_or(Ok(64), |s| s.parse())?;
    let seconds: u64 = args.get(3).map_or(Ok(10), |s| s.parse())?;
    let samples: usize = args.get(4).map_or(Ok(10_000), |s| s.parse())?;
    let rate: f64 = args.get(5).map_or(Ok(0.0), |s| s.parse())?;
    let seconds = seconds.clamp(1, 60);
    // Each caller's period at a fixed offered rate.
    let period = (rate > 0.0).then(|| Duration::from_secs_f64(concurrency as f64 / rate));

    // A few HTTP/2 connections, callers spread over them.
    let mut clients = Vec::new();
    for _ in 0..concurrency.clamp(1, 8) {
        clients.push(Client::connect(url.clone()).await?);
    }
    let home = [0.0, 0.0, 0.930172230640337, 0.0, 0.0, 0.0];
    let request =
        pb::EvaluateRequest { samples: vec![hexaslide_client::sample(0.0, home)], ..Default::default() };
    let end = Instant::now() + Duration::from_secs(seconds);
    let mut tasks = Vec::new();
    for i in 0..concurrency {
        let client = clients[i % clients.len()].clone();
        let request = request.clone();
        tasks.push(tokio::spawn(async move {
            let mut latencies = Vec::new();
            let mut errors = 0u64;
            // Callers start spread over one period.
            let mut next =
                Instant::now() + period.map_or(Duration::ZERO, |p| p.mul_f64(i as f64 / concurrency as f64));
            while next < end {
                let t = match period {
                    Some(p) => {
                        tokio::time::sleep_until(next.into()).await;
                        let t = next;
                        next += p;
                        t
                    }
                    None => {
                        next = Instant::now();
                        next
                    }
                };
                match client.evaluate(request.clone()).await {
                    Ok(_) => latencies.push(t.elapsed()),
                    Err(_) => errors += 1,
                }
            }
            (latencies, errors)
        }));
    }
    let mut all = Vec::new();
    let mut errors = 0;
    for t in tasks {
        let (l, e) = t.await?;
        all.extend(l);
        errors += e;
    }
    all.sort();
    let pct = |p: f64| {
        all.get(((all.len() as f64 * p) as usize).min(all.len().saturating_sub(1)))
            .copied()
            .unwrap_or_default()
    };
    println!(
        "gRPC evaluate, 1 sample, {concurrency} callers, {seconds} s{}: {:.0} requests/s, {errors} errors, p50 {:?}, p99 {:?}, max {:?}",
        if rate > 0.0 { format!(", offered {rate:.0} requests/s") } else { String::new() },
        all.len() as f64 / seconds as f64,
        pct(0.50),
        pct(0.99),
        all.last().copied().unwrap_or_default()
    );

    // One long request: round trip of `samples` samples on the paper's 100 mm circle.
    let w = 2.0 * std::f64::consts::PI * 40.0 / 60.0;
    let long = pb::EvaluateRequest {
        samples: (0..samples)
            .map(|i| {
                let t = i as f64 * 0.001;
                let (s, c) = (w * t).sin_cos();
                pb::SampleIn {
                    t,
                    pose: vec![0.1 * c, 0.1 * s, home[2], 0.0, 0.0, 0.0],
                    velocity: vec![-0.1 * w * s, 0.1 * w * c, 0.0, 0.0, 0.0, 0.0],
                    acceleration: vec![-0.1 * w * w * c, -0.1 * w * w * s, 0.0, 0.0, 0.0, 0.0],
                    wrench: None,
                }
            })
            .collect(),
        ..Default::default()
    };
    let client = &clients[0];
    let mut best = Duration::MAX;
    for _ in 0..5 {
        let t = Instant::now();
        let r = client.evaluate(long.clone()).await?;
        best = best.min(t.elapsed());
        assert_eq!(r.samples.len(), samples);
    }
    println!("gRPC evaluate, {samples} samples: best of 5 round trips {best:?}");

    // A plan through ten waypoints at 1 kHz (about 10,000 samples), unary and streamed.
    let corners = [
        (0.0, 0.0),
        (0.05, 0.0),
        (0.05, 0.05),
        (0.0, 0.05),
        (-0.05, 0.05),
        (-0.05, 0.0),
        (-0.05, -0.05),
        (0.0, -0.05),
        (0.05, -0.05),
        (0.05, 0.0),
    ];
    let plan = pb::PlanRequest {
        waypoints: corners
            .iter()
            .map(|&(x, y)| pb::Waypoint { pose: vec![x, y, 0.93, 0.0, 0.0, 0.0], ..Default::default() })
            .collect(),
        limits: Some(pb::PoseLimits {
            velocity: vec![0.049, 0.049, 0.049, 1.0, 1.0, 1.0],
            acceleration: vec![0.5, 0.5, 0.5, 5.0, 5.0, 5.0],
            ..Default::default()
        }),
        // The README's figures are of this plan under coordinate timing.
        timing: pb::Timing::Coordinate as i32,
        ..Default::default()
    };
    let (mut unary, mut streamed) = (Duration::MAX, Duration::MAX);
    let mut count = 0;
    for _ in 0..5 {
        let t = Instant::now();
        count = client.plan(plan.clone()).await?.sample_count;
        unary = unary.min(t.elapsed());
        let t = Instant::now();
        hexaslide_client::collect_plan(client.plan_stream(plan.clone()).await?).await?;
        streamed = streamed.min(t.elapsed());
    }
    println!("gRPC plan, {count} samples: best of 5 round trips {unary:?} (Plan), {streamed:?} (PlanStream)");
    Ok(())
}
