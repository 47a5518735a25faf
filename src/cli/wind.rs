//! `cablesweep wind SCENARIO.toml --point X,Y,Z [--point …] --dt S --t-end S [--set …]
//! --out FILE.csv`: the scenario's wind field (mean × profile + turbulence + gusts, exactly,
//! without the cable's stations) at fixed points on a time grid, so the field can be checked
//! against its spectra with other tools. Columns `t_s,point,u_mps,v_mps,w_mps`: `point` is the
//! 0-based index of `--point`, u, v, w the wind along n1, n2, n3.

use super::{load_scenario, parse_sets, CliError, ExitCode};
use crate::trajectory::Vec3;
use crate::wind::WindField;
use clap::Args;
use std::io::Write;
use std::path::PathBuf;

#[derive(Debug, Clone, Args)]
pub struct WindArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// A point X,Y,Z (m, scenario frame); repeat for several.
    #[arg(long = "point", value_name = "X,Y,Z", required = true)]
    pub points: Vec<String>,
    /// Time step of the grid, s.
    #[arg(long)]
    pub dt: f64,
    /// Last time of the grid (the grid is 0, dt, 2dt, … ≤ t_end), s.
    #[arg(long = "t-end")]
    pub t_end: f64,
    /// Override a scenario field: dotted.key=value, the value parsed as TOML.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// The CSV file to write.
    #[arg(long)]
    pub out: PathBuf,
}

fn parse_point(s: &str) -> Result<Vec3, CliError> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let bad = || CliError::invalid(format!("invalid --point `{s}`: expected X,Y,Z (m)"));
    if parts.len() != 3 {
        return Err(bad());
    }
    let mut c = [0.0; 3];
    for (i, p) in parts.iter().enumerate() {
        c[i] = p.parse::<f64>().map_err(|_| bad())?;
        if !c[i].is_finite() {
            return Err(bad());
        }
    }
    Ok(Vec3::new(c[0], c[1], c[2]))
}

/// Validates everything, then writes the table (nothing is written on an invalid input).
pub fn wind_command(args: &WindArgs) -> Result<ExitCode, CliError> {
    let overrides = parse_sets(&args.set)?;
    let points = args
        .points
        .iter()
        .map(|p| parse_point(p))
        .collect::<Result<Vec<_>, _>>()?;
    if !(args.dt.is_finite() && args.dt > 0.0) {
        return Err(CliError::invalid(format!(
            "--dt must be > 0, got {}",
            args.dt
        )));
    }
    if !(args.t_end.is_finite() && args.t_end >= 0.0) {
        return Err(CliError::invalid(format!(
            "--t-end must be ≥ 0, got {}",
            args.t_end
        )));
    }
    let steps = (args.t_end / args.dt + 1e-9).floor();
    if steps > 1e8 {
        return Err(CliError::invalid("--t-end / --dt exceeds 1e8 samples"));
    }
    let text = std::fs::read_to_string(&args.scenario)
        .map_err(|e| CliError::io(format!("cannot read {}: {e}", args.scenario.display())))?;
    let scenario = load_scenario(&text, &args.scenario.display().to_string(), &overrides)?;
    let field = WindField::new(&scenario.environment.wind);
    let file = std::fs::File::create(&args.out)
        .map_err(|e| CliError::io(format!("cannot write {}: {e}", args.out.display())))?;
    let mut w = std::io::BufWriter::new(file);
    let io = |e: std::io::Error| CliError::io(format!("cannot write {}: {e}", args.out.display()));
    writeln!(w, "t_s,point,u_mps,v_mps,w_mps").map_err(io)?;
    for i in 0..=(steps as u64) {
        let t = i as f64 * args.dt;
        for (p, x) in points.iter().enumerate() {
            let v = field.velocity(x, t);
            writeln!(w, "{t},{p},{},{},{}", v.x, v.y, v.z).map_err(io)?;
        }
    }
    w.flush().map_err(io)?;
    Ok(ExitCode::Ok)
}
