//! The `skyrast` command line.
//!
//! Exit codes: 0 success, 2 usage or input errors (the message names the file and the problem),
//! 1 anything else. Output files are written whole or not at all.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use skyrast::{with_threads, Error, RasterConfig, Scene};

#[derive(Parser)]
#[command(name = "skyrast", version, about = "Bit-exact CPU rasterizer for skyboxes and cube-map environment mapping")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene (or the built-in default scene) to a PNG.
    Render {
        /// Scene file (TOML); without it, the built-in default scene.
        scene: Option<PathBuf>,
        /// Output PNG.
        #[arg(short, long)]
        output: PathBuf,
        /// Worker threads (the bytes are the same for any count).
        #[arg(long, default_value_t = default_threads())]
        threads: usize,
        /// Tile size in pixels, even, 2..=4096 (the bytes are the same for any size).
        #[arg(long, default_value_t = RasterConfig::DEFAULT_TILE_SIZE)]
        tile_size: u32,
        /// Print pipeline statistics per draw to stderr.
        #[arg(long)]
        stats: bool,
    },
}

fn default_threads() -> usize {
    std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
}

fn run(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Command::Render { scene, output, threads, tile_size, stats } => {
            let config = RasterConfig::try_new(tile_size)?;
            let scene = match &scene {
                Some(path) => Scene::load(path)?,
                None => Scene::default_scene()?,
            };
            let frame = with_threads(threads, || scene.render(config))??;
            frame.color.save_png(&output)?;
            if stats {
                for d in &frame.draws {
                    eprintln!("{:<20} {}", d.name, d.stats);
                }
            }
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("skyrast: error: {e}");
            ExitCode::from(if e.is_input_error() { 2 } else { 1 })
        }
    }
}
