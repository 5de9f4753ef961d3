//! Opening what a command reads: a recording with its reading options and `--nav` merged in,
//! and the engine parameters with `--motion` over them. Shared by every command (and by
//! `calibrate.rs`), so no command module imports another.

use std::path::Path;

use sonarwall::engine::Params;
use sonarwall::engine::params::MotionChoice;
use sonarwall::source::file::{self, Format, ReadOptions};
use sonarwall::source::wire::{HeadGeometry, PingOptions};

use super::Failure;
use super::args::InputArgs;

/// The reading options `--sound-speed`, `--nibbles`, `--mount-offset`, `--reversed` and
/// `--untimed-interval` give, checked.
pub(super) fn read_options(a: &InputArgs) -> Result<(Option<Format>, ReadOptions), Failure> {
    if !(a.sound_speed.is_finite() && (1000.0..=2000.0).contains(&a.sound_speed)) {
        return Err(Failure::Usage(format!(
            "--sound-speed {}: expected 1000–2000 m/s",
            a.sound_speed
        )));
    }
    if !(a.untimed_interval.is_finite() && a.untimed_interval > 0.0) {
        return Err(Failure::Usage(
            "--untimed-interval: expected a positive number of seconds".into(),
        ));
    }
    let opts = ReadOptions {
        tritech: PingOptions {
            speed_of_sound: a.sound_speed,
            nibbles: a.nibbles,
            geometry: HeadGeometry {
                offset_deg: a.mount_offset,
                reversed: a.reversed,
            },
        },
        untimed_interval_s: a.untimed_interval,
        keep_frames: true,
    };
    Ok((a.input_format, opts))
}

/// A recording as `--input-format` and the reading options say, with `--nav` merged in.
pub(super) fn open(
    path: &Path,
    input: &InputArgs,
) -> Result<Box<dyn file::Recording + Send>, Failure> {
    let (format, opts) = read_options(input)?;
    let rec = file::open(path, format, &opts).map_err(|e| Failure::Input(e.to_string()))?;
    with_nav(rec, input)
}

/// The recording with `--nav`'s fixes merged in (reported on stderr), or as it is.
fn with_nav(
    rec: Box<dyn file::Recording + Send>,
    input: &InputArgs,
) -> Result<Box<dyn file::Recording + Send>, Failure> {
    use sonarwall::source::file::nav_csv::{NavLog, WithNav};
    let Some(nav) = &input.nav else {
        return Ok(rec);
    };
    let log = NavLog::open(nav).map_err(|e| Failure::Input(e.to_string()))?;
    eprintln!("{}: {}", nav.display(), log.summary());
    Ok(Box::new(WithNav::new(rec, log)))
}

/// [`open`] for commands that only extract: pings drop the frames they arrived in.
pub(super) fn open_to_extract(
    path: &Path,
    input: &InputArgs,
) -> Result<Box<dyn file::Recording + Send>, Failure> {
    let (format, mut opts) = read_options(input)?;
    opts.keep_frames = false;
    let rec = file::open(path, format, &opts).map_err(|e| Failure::Input(e.to_string()))?;
    with_nav(rec, input)
}

/// Parameters from a TOML file, or the defaults, with `--motion` over the file's
/// `motion.source` when given.
pub fn load_params(path: Option<&Path>, motion: Option<MotionChoice>) -> Result<Params, Failure> {
    let mut params = match path {
        None => Params::default(),
        Some(path) => {
            let text = sonarwall::source::user_files::read_text(
                path,
                sonarwall::engine::params::MAX_TOML_BYTES,
            )
            .map_err(Failure::Input)?;
            Params::from_toml(&text)
                .map_err(|e| Failure::Input(format!("{}: {e}", path.display())))?
        }
    };
    if let Some(m) = motion {
        params.motion.source = m;
    }
    Ok(params)
}
