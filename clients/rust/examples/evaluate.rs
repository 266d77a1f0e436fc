//! Asks a running `hexaslide serve` for its robots, the actuator forces at the paper machine's
//! home pose with the platform accelerating upwards, and the forward kinematics back from the
//! slider positions.
//!
//! ```sh
//! cargo run --release -- serve &          # in one terminal
//! cargo run -p hexaslide-client --example evaluate -- http://127.0.0.1:50051
//! # over TLS, with a token (the environment keeps the secret off the command line):
//! HEXASLIDE_CA=ca.pem HEXASLIDE_TOKEN=hxs_... cargo run -p hexaslide-client --example evaluate -- https://planner:50051
//! ```

use hexaslide_client::{Client, ClientConfig, pb};

#[tokio::main]
async fn main() -> Result<(), Box<dyn std::error::Error>> {
    let url = std::env::args().nth(1).unwrap_or_else(|| "http://127.0.0.1:50051".into());
    let config = ClientConfig {
        ca_pem: std::env::var_os("HEXASLIDE_CA").map(std::fs::read).transpose()?,
        token: std::env::var("HEXASLIDE_TOKEN").ok(),
        ..Default::default()
    };
    let client = Client::connect_with(url, &config).await?;
    println!("robots: {:?}", client.robots().await?);

    let home = [0.0, 0.0, 0.930172230640337, 0.0, 0.0, 0.0];
    let mut sample = hexaslide_client::sample(0.0, home);
    // 1 m/s² along +z, which is downwards: gravity is [0, 0, 9.81] in the paper's base frame.
    sample.acceleration = vec![0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
    let answer = client
        .evaluate(pb::EvaluateRequest {
            robot: hexaslide_client::robot_named("paper"),
            samples: vec![sample],
            ..Default::default()
        })
        .await?;
    let s = &answer.samples[0];
    println!("slider positions (m): {:?}", s.slider_position);
    println!("actuator forces (N):  {:?}", s.force);
    println!("ok: {:?}, violations: {:?}", answer.ok, answer.violation_count);

    let fk =
        client.fk(pb::FkRequest { slider_position: s.slider_position.clone(), ..Default::default() }).await?;
    println!("pose from FK: {:?} after {} iterations (residual {:e} m)", fk.pose, fk.iterations, fk.residual);

    // Errors carry the field: a pose of five numbers.
    let bad = pb::EvaluateRequest {
        samples: vec![pb::SampleIn { pose: vec![0.0; 5], ..Default::default() }],
        ..Default::default()
    };
    if let Err(status) = client.evaluate(bad).await {
        println!(
            "error: {:?} {} (field {:?})",
            status.code(),
            status.message(),
            hexaslide_client::bad_field(&status)
        );
    }
    Ok(())
}
