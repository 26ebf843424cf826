//! `talus`: the command line of the Talus DEM engine (contract: docs/interface.md).
//!
//! Exit status: 0 success, 2 bad input (scene, CSV, options, output directory), 3 run aborted
//! as unstable, 130 run interrupted by SIGINT/SIGTERM (state written).

/// `println!` that ignores a closed stdout (e.g. `talus mass X.stl | head -1`) instead of panicking.
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

/// `eprintln!` that ignores a closed stderr (e.g. `talus run S 2>&1 | head -1`) instead of
/// panicking: the run goes on and writes its files.
macro_rules! errln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}

mod args;
mod drum;
mod plot;
mod repose;
mod resume;
mod run;
mod shape_cmd;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// Talus: discrete element simulation of spheres and (soon) arbitrary solids.
#[derive(Parser, Debug)]
#[command(name = "talus", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// A coordinate axis.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    fn index(self) -> usize {
        self as usize
    }
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a scene and write its output directory.
    Run {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Output directory (default: [output] dir of the scene, relative to the working directory).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override one scene value by its dotted path, e.g. --set simulation.dt=1e-5 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Worker threads, 1 to 1024 (default: all cores). Results do not depend on it.
        #[arg(long, value_name = "N", value_parser = args::threads, allow_hyphen_values = true)]
        threads: Option<usize>,
        /// No progress bar and no summary line.
        #[arg(long)]
        quiet: bool,
        /// Continue from a checkpoint (OUT/checkpoints/step-NNNNNNNNN.ckpt) of this scene.
        #[arg(long)]
        resume: Option<PathBuf>,
    },
    /// Validate a scene: exit 0, or exit 2 with every error found.
    Check {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Override one scene value (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// Heap metrics (repose angle, height, retained count) of end states.
    Repose {
        /// Run directories, final.csv files or LIGGGHTS dumps (several: one line each, one plot).
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// Vertical axis.
        #[arg(long, value_enum, default_value_t = Axis::Y)]
        axis: Axis,
        /// Base radius for the fixed-base angle (default: from the fixed particles).
        #[arg(long, value_name = "R", value_parser = args::base_radius, allow_hyphen_values = true)]
        base_radius: Option<f64>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Write a PNG of the heap profile(s) with the fitted line(s).
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Legend labels for the plot, one per input (default: the input paths).
        #[arg(long = "label", allow_negative_numbers = true)]
        labels: Vec<String>,
    },
    /// Dynamic angle of repose of a rotating drum: the free surface's slope across the drum,
    /// averaged over the snapshots, with its spread, the Froude number and the flow regime.
    Drum {
        /// A run directory (its VTK series and scene.toml), or particle files (Talus CSVs,
        /// LIGGGHTS dumps) with --scene.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// The scene that defines the drum (default: the run directory's scene.toml).
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Use the run's snapshots from this time on [s] (default: its second half).
        #[arg(long, value_name = "T", allow_hyphen_values = true)]
        from: Option<f64>,
        /// ... up to this time [s] (default: the last).
        #[arg(long, value_name = "T", allow_hyphen_values = true)]
        to: Option<f64>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Write a PNG of the mean free surface and the mean angle.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Particle files of another run of the same drum (e.g. LIGGGHTS dumps) to compare with.
        #[arg(long, num_args = 1..)]
        vs: Vec<PathBuf>,
        /// The label of --vs.
        #[arg(long, default_value = "other")]
        vs_label: String,
    },
    /// Exact mass properties of an STL solid (file frame; inertia about the centre of mass).
    Mass {
        /// The STL file (ASCII or binary).
        shape: PathBuf,
        /// Density (default 1: volume-weighted properties).
        #[arg(long, default_value_t = 1.0, value_name = "RHO", value_parser = args::density, allow_hyphen_values = true)]
        density: f64,
        /// Multiply coordinates by this (e.g. 0.001 for a file in mm).
        #[arg(long, default_value_t = 1.0, value_name = "S", value_parser = args::scale, allow_hyphen_values = true)]
        scale: f64,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Overlap regions of B posed against A (in their file frames; convex or not), as the contact model sees them.
    Overlap {
        /// A: an STL file, or plane:nx,ny,nz,d (the half-space n·x < d is solid).
        #[arg(value_parser = shape_cmd::parse_overlap_a)]
        a: shape_cmd::OverlapA,
        /// B: an STL file.
        b: PathBuf,
        #[command(flatten)]
        pose: Pose,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Solid volume fraction (colour function) of an STL solid on a Cartesian grid, as VTK image data.
    Lambda {
        /// The STL file.
        shape: PathBuf,
        /// Grid cell size (after --scale).
        #[arg(long, value_name = "H", value_parser = args::cell, allow_hyphen_values = true)]
        cell: f64,
        #[command(flatten)]
        pose: Pose,
        /// Output file (.vti).
        #[arg(long)]
        out: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

/// Scale and pose of a mesh: rotated about its centre of mass, then translated.
#[derive(clap::Args, Debug)]
struct Pose {
    /// Multiply the meshes' coordinates by this (e.g. 0.001 for files in mm).
    #[arg(long, default_value_t = 1.0, value_name = "S", value_parser = args::scale, allow_hyphen_values = true)]
    scale: f64,
    /// Move the (second) body by x,y,z after the rotation.
    #[arg(long, value_parser = shape_cmd::parse_vec3, allow_hyphen_values = true)]
    translate: Option<talus_core::Vec3>,
    /// Rotate the (second) body about its centre of mass: axis x,y,z and angle in degrees.
    #[arg(long, value_parser = shape_cmd::parse_rotation, allow_hyphen_values = true)]
    rotate: Option<talus_core::Quat>,
}

impl Pose {
    fn parts(&self) -> (f64, talus_core::Vec3, talus_core::Quat) {
        (
            self.scale,
            self.translate.unwrap_or(talus_core::Vec3::ZERO),
            self.rotate.unwrap_or(talus_core::Quat::IDENTITY),
        )
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let code = match cli.command {
        Command::Run {
            scene,
            out,
            sets,
            threads,
            quiet,
            resume,
        } => run::run(&scene, out, &sets, threads, quiet, resume),
        Command::Check { scene, sets } => run::check(&scene, &sets),
        Command::Drum {
            inputs,
            scene,
            from,
            to,
            json,
            plot,
            vs,
            vs_label,
        } => drum::drum(&drum::DrumArgs {
            inputs: &inputs,
            scene: scene.as_deref(),
            from,
            to,
            json,
            plot: plot.as_deref(),
            vs: &vs,
            vs_label: &vs_label,
        }),
        Command::Repose {
            inputs,
            axis,
            base_radius,
            json,
            plot,
            labels,
        } => repose::repose(&inputs, axis.index(), base_radius, json, plot.as_deref(), &labels),
        Command::Overlap { a, b, pose, json } => {
            let (scale, translate, rotate) = pose.parts();
            shape_cmd::overlap(&a, &b, scale, translate, rotate, json)
        }
        Command::Mass {
            shape,
            density,
            scale,
            json,
        } => shape_cmd::mass(&shape, density, scale, json),
        Command::Lambda {
            shape,
            cell,
            pose,
            out,
            json,
        } => {
            let (scale, translate, rotate) = pose.parts();
            shape_cmd::lambda(&shape, cell, scale, translate, rotate, &out, json)
        }
    };
    ExitCode::from(code)
}
