//! The `hexaslide` command. Thin: parse arguments, read input, call the library, print.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand, ValueEnum};

use hexaslide::api::plan::PlanRequest;
use hexaslide::api::{self, ApiError, ErrorKind, EvaluateRequest, FkRequest, RobotFile, Robots};
use hexaslide::kinematics::LinkModel;
use hexaslide::plot::{self, PlotLimits};
use hexaslide::study::{STUDY_RPMS, circle_study};

#[derive(Parser)]
#[command(
    name = "hexaslide",
    version,
    about = "Kinematics, dynamics and motion planning for 6-DOF PUS HexaSlide machines"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Input and output of the JSON commands.
#[derive(clap::Args)]
struct JsonIo {
    /// Request file, or `-` for standard input.
    #[arg(long, short)]
    input: PathBuf,
    /// Extra robot files (TOML or JSON) to make known by name, besides the built-in "paper".
    #[arg(long = "robot-file", value_name = "FILE")]
    robot_files: Vec<PathBuf>,
    /// Indent the JSON output.
    #[arg(long)]
    pretty: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Inverse kinematics and dynamics of platform samples: JSON request in, JSON (or CSV)
    /// answer out.
    Evaluate {
        #[command(flatten)]
        io: JsonIo,
        /// Print the samples as CSV instead of JSON (columns named as in `plan --csv`).
        #[arg(long, conflicts_with = "pretty")]
        csv: bool,
        /// Also write the figure (SVG: slider position, speed, acceleration, force, limits and
        /// violations) to this file.
        #[arg(long, value_name = "FILE")]
        svg: Option<PathBuf>,
        /// Also write the figure as PNG to this file (a build with the `png` feature).
        #[arg(long, value_name = "FILE")]
        png: Option<PathBuf>,
    },
    /// Plan a trajectory through Cartesian waypoints, or a G-code program: JSON request in; JSON
    /// (or CSV) samples with slider motion, feedforward forces and limit checks out.
    Plan {
        /// Request file (JSON), or `-` for standard input. With --gcode: the other plan options
        /// (robot, limits, gcode_options, ...), without waypoints.
        #[arg(long, short, required_unless_present = "gcode")]
        input: Option<PathBuf>,
        /// A G-code program (`-` for standard input) planned in place of the request's
        /// waypoints.
        #[arg(long, value_name = "FILE")]
        gcode: Option<PathBuf>,
        /// Extra robot files (TOML or JSON) to make known by name, besides the built-in "paper".
        #[arg(long = "robot-file", value_name = "FILE")]
        robot_files: Vec<PathBuf>,
        /// Indent the JSON output.
        #[arg(long)]
        pretty: bool,
        /// Print the samples as CSV instead of JSON (violations go to standard error).
        #[arg(long, conflicts_with = "pretty")]
        csv: bool,
        /// Also write the figure (SVG: slider position, speed, acceleration, force, limits and
        /// violations) to this file.
        #[arg(long, value_name = "FILE")]
        svg: Option<PathBuf>,
        /// Also write the figure as PNG to this file (a build with the `png` feature).
        #[arg(long, value_name = "FILE")]
        png: Option<PathBuf>,
    },
    /// Translate a G-code program into waypoints (the plan request's form), warnings and a
    /// source map (waypoint -> line), as JSON, without planning.
    Gcode {
        /// The program, or `-` for standard input.
        file: PathBuf,
        /// `gcode_options` as a JSON file (units, start, work_origin, work_rotation, angles,
        /// rapid, plain_g64_tolerance).
        #[arg(long, value_name = "FILE")]
        options: Option<PathBuf>,
        /// The robot whose home is the default start and work origin (and whose gravity sets
        /// the default work rotation).
        #[arg(long, default_value = api::DEFAULT_ROBOT)]
        robot: String,
        /// Extra robot files (TOML or JSON) to make known by name, besides the built-in "paper".
        #[arg(long = "robot-file", value_name = "FILE")]
        robot_files: Vec<PathBuf>,
        /// Indent the JSON output.
        #[arg(long)]
        pretty: bool,
    },
    /// Forward kinematics: slider positions -> platform pose. JSON request in, JSON answer out.
    Fk(#[command(flatten)] JsonIo),
    /// The datasheet at a reference pose (default home), with a payload: travel per coordinate,
    /// speed, acceleration and load capacity, each with its binding limit and leg. JSON in and out.
    Capacity(#[command(flatten)] JsonIo),
    /// A workspace map (a slice, a box of positions or a grid of tilts) with per-point limit
    /// measures and summaries: JSON request in; JSON, CSV or an SVG heat map out.
    Workspace {
        /// Request file (JSON), or `-` for standard input.
        #[arg(long, short)]
        input: PathBuf,
        /// Extra robot files (TOML or JSON) to make known by name, besides the built-in "paper".
        #[arg(long = "robot-file", value_name = "FILE")]
        robot_files: Vec<PathBuf>,
        /// Indent the JSON output.
        #[arg(long)]
        pretty: bool,
        /// Print the points as CSV instead of JSON (the summary goes to standard error).
        #[arg(long, conflicts_with_all = ["pretty", "svg"])]
        csv: bool,
        /// Print an SVG heat map of this measure instead of JSON (a slice or tilt grid).
        #[arg(long, value_enum, value_name = "MEASURE", conflicts_with = "pretty")]
        svg: Option<Heat>,
    },
    /// Fit the robot's geometry to measurements of the real machine (tracker poses, target
    /// points, ball-bar lengths): JSON request in, JSON answer (the calibrated robot file, the
    /// parameters with their uncertainties, the errors before and after) out.
    Calibrate {
        /// Request file (JSON), or `-` for standard input.
        #[arg(long, short)]
        input: PathBuf,
        /// Extra robot files (TOML or JSON) to make known by name, besides the built-in "paper".
        #[arg(long = "robot-file", value_name = "FILE")]
        robot_files: Vec<PathBuf>,
        /// Indent the JSON output.
        #[arg(long)]
        pretty: bool,
        /// Also write the calibrated robot file here: TOML with units as comments, or JSON for
        /// a name ending in `.json`. Written only when the fit succeeds.
        #[arg(long, value_name = "FILE")]
        output: Option<PathBuf>,
        /// Also write the picture of each measurement's error before and after here (SVG).
        /// Written only when the fit succeeds.
        #[arg(long, value_name = "FILE")]
        svg: Option<PathBuf>,
    },
    /// Choose poses to measure for a calibration: within every limit, well conditioned.
    /// JSON request in (robot, count, kind, region), JSON answer (poses, condition,
    /// random_condition) out.
    CalibrationPoses(#[command(flatten)] JsonIo),
    /// Print a robot's description (the built-in "paper" by default) as a robot file.
    Robot {
        /// Robot name.
        #[arg(default_value = api::DEFAULT_ROBOT)]
        name: String,
        /// Extra robot files (TOML or JSON) to make known by name, besides the built-in "paper".
        #[arg(long = "robot-file", value_name = "FILE")]
        robot_files: Vec<PathBuf>,
        /// Output format (TOML with each value's unit as a comment, or JSON).
        #[arg(long, value_enum, default_value_t = Format::Toml)]
        format: Format,
    },
    /// Reproduce the paper's Section 4 study: forces on the 100 mm circle at 20, 40 and 60 rpm
    /// with their link-inertia and friction parts; prints a summary, writes CSV files.
    Study {
        /// Directory for the CSV files (one per speed).
        #[arg(long, default_value = "study")]
        out: PathBuf,
        /// Also write the paper's figures (SVG) to this directory: forces.svg (all speeds),
        /// link_inertia_<rpm>rpm.svg and friction_<rpm>rpm.svg (one per speed).
        #[arg(long, value_name = "DIR")]
        svg: Option<PathBuf>,
        /// Also write the same figures as PNG to this directory (a build with the `png` feature).
        #[arg(long, value_name = "DIR")]
        png: Option<PathBuf>,
        /// Speeds (rpm).
        #[arg(long, value_delimiter = ',', default_values_t = STUDY_RPMS)]
        rpm: Vec<f64>,
        /// Link model.
        #[arg(long, value_enum, default_value_t = Model::Slender)]
        link_model: Model,
        /// The robot to study (the circle is centred on its home pose).
        #[arg(long, default_value = api::DEFAULT_ROBOT)]
        robot: String,
        /// Extra robot files (TOML or JSON) to make known by name, besides the built-in "paper".
        #[arg(long = "robot-file", value_name = "FILE")]
        robot_files: Vec<PathBuf>,
    },
    /// Serve the HTTP/JSON and gRPC APIs (two listeners, one process) until SIGINT or SIGTERM.
    Serve {
        /// HTTP/JSON listener [default: 127.0.0.1:8080, or the config file's, or HEXASLIDE_HTTP].
        #[arg(long, value_name = "ADDR")]
        http: Option<std::net::SocketAddr>,
        /// gRPC listener [default: 127.0.0.1:50051, or the config file's, or HEXASLIDE_GRPC].
        #[arg(long, value_name = "ADDR")]
        grpc: Option<std::net::SocketAddr>,
        /// Configuration file (TOML): addresses, robot directory, TLS, tokens, limits, shutdown.
        #[arg(long, value_name = "FILE")]
        config: Option<PathBuf>,
        /// Allow a non-loopback address without TLS or without tokens (as `insecure = true`).
        #[arg(long)]
        insecure: bool,
        /// Directory of robot files (`*.toml`, `*.json`), reloaded on SIGHUP [default: the
        /// config file's robot_dir, or HEXASLIDE_ROBOT_DIR].
        #[arg(long, value_name = "DIR")]
        robot_dir: Option<PathBuf>,
    },
    /// Exit 0 if a running server is healthy (gRPC health check, or GET /readyz), else 1.
    Healthcheck {
        /// gRPC target to check: HOST:PORT, http://HOST:PORT or https://HOST:PORT (TLS)
        /// [default: 127.0.0.1:50051].
        #[arg(long, value_name = "TARGET", conflicts_with = "http")]
        grpc: Option<String>,
        /// HTTP target to check instead (GET /readyz), in the same forms.
        #[arg(long, value_name = "TARGET")]
        http: Option<String>,
        /// CA certificate (PEM) of the server's certificate; implies TLS.
        #[arg(long, value_name = "FILE")]
        ca: Option<PathBuf>,
        /// Client certificate (PEM), for a server with mutual TLS.
        #[arg(long, value_name = "FILE", requires = "key")]
        cert: Option<PathBuf>,
        /// Client key (PEM).
        #[arg(long, value_name = "FILE", requires = "cert")]
        key: Option<PathBuf>,
        /// Name the server's certificate must carry [default: the target's host].
        #[arg(long, value_name = "NAME")]
        server_name: Option<String>,
    },
    /// Mint an access token: prints its entry for `[auth] tokens_file` (standard output) and
    /// the secret, once (standard error, as `secret: hxs_...`). The secret is not stored.
    Token {
        /// The token's name (shown in logs and metrics).
        #[arg(long)]
        name: String,
        /// Scopes: robots, compute, metrics (repeat or separate with commas).
        #[arg(long = "scope", value_delimiter = ',', required = true)]
        scopes: Vec<String>,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum Format {
    Toml,
    Json,
}

/// The measure of a workspace heat map.
#[derive(Clone, Copy, ValueEnum)]
enum Heat {
    StrokeMargin,
    JointAngle,
    T1Condition,
    ForceRatio,
}

#[derive(Clone, Copy, ValueEnum)]
enum Model {
    Slender,
    Exact,
}

/// Exit codes: 0 success, 2 invalid input (or unknown robot), 3 infeasible request (self-locking
/// included), 1 other.
fn exit_code(e: &ApiError) -> ExitCode {
    match e.kind {
        ErrorKind::Infeasible | ErrorKind::SelfLocking => ExitCode::from(3),
        _ => ExitCode::from(2),
    }
}

fn read_input(path: &Path) -> anyhow::Result<String> {
    let mut s = String::new();
    if path == Path::new("-") {
        std::io::stdin().read_to_string(&mut s).context("reading standard input")?;
    } else {
        s = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    }
    Ok(s)
}

/// Reads a robot file, TOML unless it ends in `.json`.
fn read_robot_file(path: &Path) -> anyhow::Result<Result<hexaslide::model::Robot, ApiError>> {
    let text = read_input(path)?;
    let file = if path.extension().is_some_and(|e| e == "json") {
        RobotFile::from_json_str(&text)
    } else {
        RobotFile::from_toml_str(&text)
    };
    Ok(file.and_then(|f| f.to_robot()))
}

fn fail(context: &str, e: &ApiError) -> ExitCode {
    let field = if e.field.is_empty() { String::new() } else { format!("{}: ", e.location()) };
    eprintln!("error: {context}{field}{}", e.message);
    if let Some(d) = &e.details {
        eprintln!("details: {d}");
    }
    exit_code(e)
}

/// Standard output, buffered in large blocks: the answers are long, and the line-buffered
/// stdout would write (and scan for newlines) in small pieces.
fn stdout() -> std::io::BufWriter<std::io::StdoutLock<'static>> {
    std::io::BufWriter::with_capacity(1 << 16, std::io::stdout().lock())
}

/// Reads a JSON request, runs it against the built-in robots plus `robot_files`, prints the
/// JSON answer.
fn json_command<Req, Resp>(
    input: &Path,
    robot_files: &[PathBuf],
    pretty: bool,
    f: impl FnOnce(&Robots, Req) -> Result<Resp, ApiError>,
) -> anyhow::Result<ExitCode>
where
    Req: serde::de::DeserializeOwned,
    Resp: serde::Serialize,
{
    output_command(input, robot_files, f, |out, resp| {
        if pretty {
            serde_json::to_writer_pretty(&mut *out, resp)?;
        } else {
            serde_json::to_writer(&mut *out, resp)?;
        }
        writeln!(out)?;
        Ok(())
    })
}

/// Reads a JSON request, runs it, and writes the answer with `write` to standard output.
fn output_command<Req, Resp>(
    input: &Path,
    robot_files: &[PathBuf],
    f: impl FnOnce(&Robots, Req) -> Result<Resp, ApiError>,
    write: impl FnOnce(&mut dyn Write, &Resp) -> anyhow::Result<()>,
) -> anyhow::Result<ExitCode>
where
    Req: serde::de::DeserializeOwned,
{
    let robots = match load_robots(robot_files)? {
        Ok(r) => r,
        Err(code) => return Ok(code),
    };
    let text = read_input(input)?;
    let req: Req = match api::from_json(&text) {
        Ok(r) => r,
        Err(e) => return Ok(fail("", &e)),
    };
    match f(&robots, req) {
        Ok(resp) => {
            let mut out = stdout();
            write(&mut out, &resp)?;
            out.flush()?;
            Ok(ExitCode::SUCCESS)
        }
        Err(e) => Ok(fail("", &e)),
    }
}

/// The plan request of `hexaslide plan`: the `--input` file's and, with `--gcode`, the program
/// in place of its waypoints (which it must then not have).
fn plan_request(input: Option<&Path>, gcode: Option<&Path>) -> anyhow::Result<Result<PlanRequest, ApiError>> {
    if input == Some(Path::new("-")) && gcode == Some(Path::new("-")) {
        return Ok(Err(ApiError::invalid("--gcode", "--input and --gcode cannot both read standard input")));
    }
    let text = match input {
        Some(path) => read_input(path)?,
        None => "{}".to_string(),
    };
    let mut req: PlanRequest = match api::from_json(&text) {
        Ok(r) => r,
        Err(e) => return Ok(Err(e)),
    };
    if let Some(path) = gcode {
        for (given, field) in [(req.waypoints.is_some(), "waypoints"), (req.gcode.is_some(), "gcode")] {
            if given {
                return Ok(Err(ApiError::invalid(
                    field,
                    "--gcode gives the program: the --input request must not contain waypoints or gcode",
                )));
            }
        }
        req.gcode = Some(read_input(path)?);
    }
    Ok(Ok(req))
}

/// `hexaslide plan`: the JSON answer (or with `csv` the samples as CSV).
fn plan_command(
    input: Option<&Path>,
    gcode: Option<&Path>,
    robot_files: &[PathBuf],
    pretty: bool,
    csv: bool,
    svg: Option<&Path>,
    png: Option<&Path>,
) -> anyhow::Result<ExitCode> {
    if let Err(e) = png_available(png) {
        return Ok(fail("", &e));
    }
    let robots = match load_robots(robot_files)? {
        Ok(r) => r,
        Err(code) => return Ok(code),
    };
    let req = match plan_request(input, gcode)? {
        Ok(r) => r,
        Err(e) => return Ok(fail("", &e)),
    };
    let resp = match api::plan::run_plan(&robots, &req, api::plan::MAX_SAMPLES) {
        Ok(r) => r,
        Err(e) => return Ok(fail("", &e)),
    };
    if svg.is_some() || png.is_some() {
        // The robot resolved again for its limits (the plan succeeded, so it resolves).
        let robot = match robots.resolve(&req.robot) {
            Ok(r) => r,
            Err(e) => return Ok(fail("", &e)),
        };
        write_figure(svg, png, &plot::plan_svg(&resp, &PlotLimits::of(&robot)))?;
    }
    if csv {
        return write_csv(&resp);
    }
    write_json(&resp, pretty)?;
    Ok(ExitCode::SUCCESS)
}

/// Writes a figure (or any text) to `path`.
fn write_file(path: &Path, text: impl AsRef<[u8]>) -> anyhow::Result<()> {
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

/// Refuses `--png` in a build without the `png` feature, before any work.
fn png_available(png: Option<&Path>) -> Result<(), ApiError> {
    if png.is_some() && !cfg!(feature = "png") {
        return Err(ApiError::invalid(
            "--png",
            "this hexaslide is built without PNG support (cargo build --features png)",
        ));
    }
    Ok(())
}

/// The PNG of a figure, at twice its size (crisp on screens and in print).
#[cfg(feature = "png")]
fn png_of(svg: &str) -> anyhow::Result<Vec<u8>> {
    Ok(plot::png::svg_to_png(svg, 2.0)?)
}

#[cfg(not(feature = "png"))]
fn png_of(_svg: &str) -> anyhow::Result<Vec<u8>> {
    anyhow::bail!("--png: this hexaslide is built without PNG support (cargo build --features png)")
}

/// Writes the figure `svg` where asked: as SVG and as PNG.
fn write_figure(svg_path: Option<&Path>, png_path: Option<&Path>, svg: &str) -> anyhow::Result<()> {
    if let Some(p) = svg_path {
        write_file(p, svg)?;
    }
    if let Some(p) = png_path {
        write_file(p, png_of(svg)?)?;
    }
    Ok(())
}

/// `hexaslide evaluate`: the JSON answer, and with `svg` its figure.
fn evaluate_command(
    io: &JsonIo,
    csv: bool,
    svg: Option<&Path>,
    png: Option<&Path>,
) -> anyhow::Result<ExitCode> {
    if let Err(e) = png_available(png) {
        return Ok(fail("", &e));
    }
    let robots = match load_robots(&io.robot_files)? {
        Ok(r) => r,
        Err(code) => return Ok(code),
    };
    let text = read_input(&io.input)?;
    let req: EvaluateRequest = match api::bulk::parse_evaluate(&text, threads()) {
        Ok(r) => r,
        Err(e) => return Ok(fail("", &e)),
    };
    let max = api::evaluate::DEFAULT_MAX_SAMPLES;
    let answer = api::bulk::evaluate_parallel(&robots, &req, max, threads(), || Ok::<_, ApiError>(()))
        .and_then(|resp| Ok((robots.resolve(&req.robot)?, resp)));
    let (robot, resp) = match answer {
        Ok(a) => a,
        Err(e) => return Ok(fail("", &e)),
    };
    if svg.is_some() || png.is_some() {
        write_figure(svg, png, &plot::evaluate_svg(&resp, &PlotLimits::of(&robot)))?;
    }
    if csv {
        let mut out = stdout();
        api::csv::write_evaluate(&mut out, &resp)?;
        out.flush()?;
    } else {
        write_evaluate_json(resp, io.pretty)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// Threads for one command's samples: the machine's cores, at most four.
fn threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get()).min(4)
}

/// The evaluate answer as [`write_json`] writes it, byte for byte, its samples encoded on
/// [`threads`] threads block after block (`api::bulk::encode_evaluate`; the answer's encoding
/// is most of a long command's time, and memory stays bounded).
fn write_evaluate_json(resp: api::EvaluateResponse, pretty: bool) -> anyhow::Result<()> {
    if pretty {
        return write_json(&resp, pretty);
    }
    let mut out = stdout();
    api::bulk::encode_evaluate(&resp, threads(), |bytes: &[u8]| out.write_all(bytes))?;
    out.flush()?;
    Ok(())
}

fn write_json<T: serde::Serialize>(value: &T, pretty: bool) -> anyhow::Result<()> {
    let mut out = stdout();
    if pretty {
        serde_json::to_writer_pretty(&mut out, value)?;
    } else {
        serde_json::to_writer(&mut out, value)?;
    }
    writeln!(out)?;
    out.flush()?;
    Ok(())
}

/// `hexaslide gcode`: the translation as JSON.
fn gcode_command(
    file: &Path,
    options: Option<&Path>,
    robot: String,
    robot_files: &[PathBuf],
    pretty: bool,
) -> anyhow::Result<ExitCode> {
    let robots = match load_robots(robot_files)? {
        Ok(r) => r,
        Err(code) => return Ok(code),
    };
    let gcode_options = match options {
        Some(path) => match api::from_json(&read_input(path)?) {
            Ok(o) => Some(o),
            Err(e) => return Ok(fail("", &e.within("gcode_options"))),
        },
        None => None,
    };
    let req = api::gcode::TranslateRequest {
        robot: api::RobotRef::Name(robot),
        gcode: read_input(file)?,
        gcode_options,
    };
    match api::gcode::translate(&robots, &req, None) {
        Ok(resp) => {
            write_json(&resp, pretty)?;
            Ok(ExitCode::SUCCESS)
        }
        Err(e) => Ok(fail("", &e)),
    }
}

/// `hexaslide plan --csv`: the samples as CSV on standard output, one row per sample.
fn write_csv(resp: &api::plan::PlanResponse) -> anyhow::Result<ExitCode> {
    let mut out = stdout();
    api::csv::write_plan(&mut out, resp)?;
    out.flush()?;
    for v in &resp.checks.violations {
        eprintln!(
            "violation: {} leg {} first at t = {} s, worst {} at t = {} s (limit {})",
            v.kind,
            v.leg.map(|l| (l + 1).to_string()).unwrap_or_else(|| "-".into()),
            v.first_time,
            v.worst_value.map(|w| w.to_string()).unwrap_or_else(|| "inf".into()),
            v.worst_time,
            v.limit
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// `hexaslide workspace`: the map as JSON, CSV (`csv`) or an SVG heat map (`svg`).
fn workspace_command(
    input: &Path,
    robot_files: &[PathBuf],
    pretty: bool,
    csv: bool,
    svg: Option<Heat>,
) -> anyhow::Result<ExitCode> {
    use api::capacity::{DEFAULT_MAX_POINTS, HeatValueDto, WorkspaceRequest, default_threads, run_workspace};
    let robots = match load_robots(robot_files)? {
        Ok(r) => r,
        Err(code) => return Ok(code),
    };
    let mut req: WorkspaceRequest = match api::from_json(&read_input(input)?) {
        Ok(r) => r,
        Err(e) => return Ok(fail("", &e)),
    };
    if let Some(h) = svg {
        req.heatmap = Some(match h {
            Heat::StrokeMargin => HeatValueDto::StrokeMargin,
            Heat::JointAngle => HeatValueDto::JointAngle,
            Heat::T1Condition => HeatValueDto::T1Condition,
            Heat::ForceRatio => HeatValueDto::ForceRatio,
        });
    }
    let resp = match run_workspace(&robots, &req, DEFAULT_MAX_POINTS, default_threads()) {
        Ok(r) => r,
        Err(e) => return Ok(fail("", &e)),
    };
    let mut out = std::io::stdout().lock();
    if csv {
        out.write_all(api::capacity::workspace_csv(&resp).as_bytes())?;
        eprintln!("summary: {}", serde_json::to_string(&resp.summary)?);
    } else if svg.is_some() {
        out.write_all(resp.svg.as_deref().unwrap_or_default().as_bytes())?;
    } else {
        drop(out);
        write_json(&resp, pretty)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// `hexaslide calibrate`: the answer as JSON; with `output`, the calibrated robot file too.
fn calibrate_command(
    input: &Path,
    robot_files: &[PathBuf],
    pretty: bool,
    output: Option<&Path>,
    svg: Option<&Path>,
) -> anyhow::Result<ExitCode> {
    use api::calibration::{CalibrateRequest, CalibrateResponse, calibrate};
    let f = |robots: &Robots, req: CalibrateRequest| {
        calibrate(robots, &req, &hexaslide::cancel::Cancel::default())
    };
    output_command(input, robot_files, f, |out, resp: &CalibrateResponse| {
        if let Some(path) = output {
            let text = if path.extension().is_some_and(|e| e == "json") {
                serde_json::to_string_pretty(&resp.robot)? + "\n"
            } else {
                resp.robot.to_toml_with_units()?
            };
            std::fs::write(path, text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        }
        if let Some(path) = svg {
            std::fs::write(path, hexaslide::plot::calibration_svg(resp))
                .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        }
        if pretty {
            serde_json::to_writer_pretty(&mut *out, resp)?;
        } else {
            serde_json::to_writer(&mut *out, resp)?;
        }
        writeln!(out)?;
        Ok(())
    })
}

/// The built-in robots plus the robot files; a bad file, or one whose name is already known
/// (built in or an earlier file), is reported and its exit code returned.
fn load_robots(robot_files: &[PathBuf]) -> anyhow::Result<Result<Robots, ExitCode>> {
    let mut robots = Robots::builtin();
    for file in robot_files {
        let added = read_robot_file(file)?.and_then(|r| robots.add(r));
        if let Err(e) = added {
            return Ok(Err(fail(&format!("{}: ", file.display()), &e)));
        }
    }
    Ok(Ok(robots))
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Evaluate { io, csv, svg, png } => evaluate_command(&io, csv, svg.as_deref(), png.as_deref()),
        Command::Plan { input, gcode, robot_files, pretty, csv, svg, png } => plan_command(
            input.as_deref(),
            gcode.as_deref(),
            &robot_files,
            pretty,
            csv,
            svg.as_deref(),
            png.as_deref(),
        ),
        Command::Gcode { file, options, robot, robot_files, pretty } => {
            gcode_command(&file, options.as_deref(), robot, &robot_files, pretty)
        }
        Command::Fk(JsonIo { input, robot_files, pretty }) => {
            json_command(&input, &robot_files, pretty, |robots, req: FkRequest| api::forward(robots, &req))
        }
        Command::Capacity(JsonIo { input, robot_files, pretty }) => {
            json_command(&input, &robot_files, pretty, |robots, req: api::capacity::CapacityRequest| {
                api::capacity::capacity(robots, &req)
            })
        }
        Command::Workspace { input, robot_files, pretty, csv, svg } => {
            workspace_command(&input, &robot_files, pretty, csv, svg)
        }
        Command::Calibrate { input, robot_files, pretty, output, svg } => {
            calibrate_command(&input, &robot_files, pretty, output.as_deref(), svg.as_deref())
        }
        Command::CalibrationPoses(JsonIo { input, robot_files, pretty }) => {
            json_command(&input, &robot_files, pretty, |robots, req: api::calibration_poses::PosesRequest| {
                api::calibration_poses::calibration_poses(robots, &req, &hexaslide::cancel::Cancel::default())
            })
        }
        Command::Robot { name, robot_files, format } => {
            let robots = match load_robots(&robot_files)? {
                Ok(r) => r,
                Err(code) => return Ok(code),
            };
            let robot = match robots.resolve(&api::RobotRef::Name(name)) {
                Ok(r) => r,
                Err(e) => return Ok(fail("", &e)),
            };
            let file = RobotFile::from_spec(robot.spec());
            let text = match format {
                Format::Toml => file.to_toml_with_units()?,
                Format::Json => serde_json::to_string_pretty(&file)? + "\n",
            };
            std::io::stdout().lock().write_all(text.as_bytes())?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Serve { http, grpc, config, insecure, robot_dir } => {
            hexaslide::service::serve_command(config.as_deref(), http, grpc, insecure, robot_dir)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Token { name, scopes } => {
            use hexaslide::service::auth::{Scope, mint};
            let mut parsed = Vec::new();
            for s in &scopes {
                match Scope::parse(s.trim()) {
                    Some(sc) => parsed.push(sc),
                    None => {
                        return Ok(fail(
                            "",
                            &ApiError::invalid(
                                "--scope",
                                format!("unknown scope {s:?}; expected robots, compute or metrics"),
                            ),
                        ));
                    }
                }
            }
            let (secret, entry) = match mint(&name, &parsed) {
                Ok(t) => t,
                Err(e) => return Ok(fail("", &ApiError::invalid("--name", e.to_string()))),
            };
            print!("{entry}");
            eprintln!("secret: {secret}");
            Ok(ExitCode::SUCCESS)
        }
        Command::Healthcheck { grpc, http, ca, cert, key, server_name } => {
            use hexaslide::service::{ClientTls, HealthTarget, healthcheck, parse_target};
            let (is_http, target) = match (http, grpc) {
                (Some(t), _) => (true, t),
                (None, t) => (false, t.unwrap_or_else(|| "127.0.0.1:50051".into())),
            };
            let (addr, https) = match parse_target(&target) {
                Ok(t) => t,
                Err(e) => {
                    eprintln!("error: {}: {e}", if is_http { "--http" } else { "--grpc" });
                    return Ok(ExitCode::from(2));
                }
            };
            let tls = (https || ca.is_some()).then_some(ClientTls { ca, cert, key, server_name });
            let target = if is_http { HealthTarget::Http(addr) } else { HealthTarget::Grpc(addr) };
            match healthcheck(target, tls) {
                Ok(()) => Ok(ExitCode::SUCCESS),
                Err(e) => {
                    eprintln!("unhealthy: {e}");
                    Ok(ExitCode::from(1))
                }
            }
        }
        Command::Study { out, rpm, link_model, svg, png, robot, robot_files } => {
            if let Err(e) = png_available(png.as_deref()) {
                return Ok(fail("", &e));
            }
            let robots = match load_robots(&robot_files)? {
                Ok(r) => r,
                Err(code) => return Ok(code),
            };
            let robot = match robots.resolve(&api::RobotRef::Name(robot)) {
                Ok(r) => r,
                Err(e) => return Ok(fail("", &ApiError { field: "--robot".into(), ..e })),
            };
            let model = match link_model {
                Model::Slender => LinkModel::Slender,
                Model::Exact => LinkModel::Exact,
            };
            std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
            for dir in svg.iter().chain(&png) {
                std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            }
            let mut runs = Vec::new();
            let mut stdout = std::io::stdout().lock();
            writeln!(
                stdout,
                "Section 4 study on {:?}: 100 mm circle about home, 3 s at 5 ms, friction and link inertia on; peak |force| per leg (N)",
                robot.name()
            )?;
            writeln!(
                stdout,
                "{:>6}  {:<16} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}",
                "rpm", "part", "leg 1", "leg 2", "leg 3", "leg 4", "leg 5", "leg 6"
            )?;
            for &speed in &rpm {
                if !(speed.is_finite() && speed >= 0.0) {
                    return Ok(fail(
                        "",
                        &ApiError::invalid("--rpm", format!("must be a finite number >= 0, got {speed}")),
                    ));
                }
                let rows = match circle_study(&robot, speed, model) {
                    Ok(rows) => rows,
                    Err(e) => {
                        let e = ApiError::infeasible(
                            "--rpm",
                            format!("robot {:?} cannot follow the circle at {speed} rpm: {e}", robot.name()),
                        );
                        return Ok(fail("", &e));
                    }
                };
                let path = out.join(format!("circle_{speed}rpm.csv"));
                let mut csv = String::from("t");
                for part in ["total", "link_inertia", "slider_friction", "u_friction", "s_friction"] {
                    for leg in 1..=6 {
                        csv.push_str(&format!(",{part}_{leg}"));
                    }
                }
                csv.push('\n');
                let mut peaks = [[0.0_f64; 6]; 5];
                for r in &rows {
                    csv.push_str(&format!("{}", r.t));
                    let parts = [
                        r.total,
                        r.parts.link_inertia,
                        r.parts.slider_friction,
                        r.parts.u_friction,
                        r.parts.s_friction,
                    ];
                    for (p, vals) in parts.iter().enumerate() {
                        for (leg, v) in vals.iter().enumerate() {
                            csv.push_str(&format!(",{v}"));
                            peaks[p][leg] = peaks[p][leg].max(v.abs());
                        }
                    }
                    csv.push('\n');
                }
                std::fs::write(&path, csv).with_context(|| format!("writing {}", path.display()))?;
                for (name, p) in
                    ["total", "link inertia", "slider friction", "U friction", "S friction"].iter().zip(peaks)
                {
                    writeln!(
                        stdout,
                        "{speed:>6}  {name:<16} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3}",
                        p[0], p[1], p[2], p[3], p[4], p[5]
                    )?;
                }
                writeln!(stdout, "        -> {}", path.display())?;
                runs.push((speed, rows));
            }
            if svg.is_some() || png.is_some() {
                for (name, figure) in plot::study_figures(&runs) {
                    let text = plot::render(&figure);
                    if let Some(dir) = &svg {
                        let path = dir.join(&name);
                        write_file(&path, &text)?;
                        writeln!(stdout, "figure -> {}", path.display())?;
                    }
                    if let Some(dir) = &png {
                        let path = dir.join(name.replace(".svg", ".png"));
                        write_file(&path, png_of(&text)?)?;
                        writeln!(stdout, "figure -> {}", path.display())?;
                    }
                }
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

// jemalloc (`hexaslide::allocator`: why, and its options).
hexaslide::jemalloc!();

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(code) => code,
        // A closed pipe (`hexaslide evaluate ... | head`) is not an error.
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}

fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>().is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            || c.downcast_ref::<serde_json::Error>()
                .and_then(|j| j.io_error_kind())
                .is_some_and(|k| k == std::io::ErrorKind::BrokenPipe)
    })
}
