//! `gkdem material show` and `gkdem material fit`: their arguments and
//! dispatch (the work is in `gkdem::output::material_report` and
//! `gkdem::output::material_fit`).

use std::path::PathBuf;

use clap::Subcommand;

use super::print_outputs;

/// `gkdem material …`.
#[derive(Subcommand)]
pub(crate) enum MaterialCommand {
    /// |E*| and φ against frequency, the creep compliance and the
    /// relaxation modulus against time, at one or more temperatures:
    /// material.md, material.csv and material.png.
    Show(MaterialShowArgs),
    /// Fit a material to dynamic modulus data (|E*|, φ at frequencies and
    /// temperatures): shift factors, a sigmoidal master curve and the GK
    /// chain; writes material.toml, fit.md and fit.png.
    Fit(MaterialFitArgs),
}

/// Arguments of `gkdem material fit`.
#[derive(clap::Args)]
pub(crate) struct MaterialFitArgs {
    /// The data: a CSV with `temperature [°C], frequency [Hz],
    /// dynamic_modulus [MPa], phase_angle [deg]` (units in the header).
    data: PathBuf,
    /// Kelvin units of the chain (1 to 4; the paper's mastic has 3).
    #[arg(long, default_value_t = 3)]
    units: usize,
    /// The reference temperature (default: the tested one nearest the median).
    #[arg(long, value_parser = parse_temperature)]
    reference_temperature: Option<gkdem::units::Temperature>,
    /// The shift law: wlf or arrhenius.
    #[arg(long, default_value = "wlf", value_parser = ["wlf", "arrhenius"])]
    shift: String,
    /// The largest RMS relative error of |E*| accepted (0.05 = 5 %).
    #[arg(long, default_value_t = 0.05)]
    max_residual: f64,
    /// Keep a fit beyond --max-residual (flagged in fit.md).
    #[arg(long)]
    accept_poor_fit: bool,
    /// The material's name (default: the data file's name).
    #[arg(long)]
    name: Option<String>,
    /// Output folder (default: out/material_<name>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print only the output folder.
    #[arg(long)]
    quiet: bool,
}

/// Arguments of `gkdem material show`.
#[derive(clap::Args)]
pub(crate) struct MaterialShowArgs {
    /// The material file (a `[material]` table).
    material: PathBuf,
    /// A temperature to show it at ("25C", "25 °C", "298.15 K"); repeat for
    /// several. Default: its reference temperature.
    #[arg(long = "temperature", value_parser = parse_temperature)]
    temperatures: Vec<gkdem::units::Temperature>,
    /// Output folder (default: out/material_<name>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print only the output folder.
    #[arg(long)]
    quiet: bool,
}

fn parse_temperature(s: &str) -> Result<gkdem::units::Temperature, String> {
    gkdem::units::Temperature::parse(s)
}

impl MaterialCommand {
    /// Whether the command was asked to be quiet.
    pub(crate) fn quiet(&self) -> bool {
        match self {
            MaterialCommand::Show(a) => a.quiet,
            MaterialCommand::Fit(a) => a.quiet,
        }
    }

    /// Run it.
    pub(crate) fn run(self) -> anyhow::Result<()> {
        match self {
            MaterialCommand::Show(a) => cmd_material_show(a),
            MaterialCommand::Fit(a) => cmd_material_fit(a),
        }
    }
}

fn cmd_material_show(args: MaterialShowArgs) -> anyhow::Result<()> {
    let (dir, md) = gkdem::output::material_report::show(
        &args.material,
        &args.temperatures,
        args.out.as_deref(),
    )?;
    print_outputs(&md, &dir, args.quiet);
    Ok(())
}

fn cmd_material_fit(args: MaterialFitArgs) -> anyhow::Result<()> {
    use gkdem::material::fit::{FitOptions, ShiftKind};
    if !(args.max_residual > 0.0 && args.max_residual < 1.0) {
        return Err(gkdem::Error::Usage(format!(
            "--max-residual {}: a fraction between 0 and 1 (0.05 = 5 %)",
            args.max_residual
        ))
        .into());
    }
    let opts = FitOptions {
        units: args.units,
        reference_temperature: args.reference_temperature,
        shift: if args.shift == "arrhenius" {
            ShiftKind::Arrhenius
        } else {
            ShiftKind::Wlf
        },
        max_residual: args.max_residual,
        accept_poor_fit: args.accept_poor_fit,
    };
    let (dir, md) = gkdem::output::material_fit::fit_command(
        &args.data,
        &opts,
        args.name.as_deref(),
        args.out.as_deref(),
    )?;
    print_outputs(&md, &dir, args.quiet);
    Ok(())
}
