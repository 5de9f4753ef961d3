//! Writers for the recording formats, so tests, the simulator and users can turn pings into
//! any of them (and check that every reader sees the same pings).

use crate::source::wire::{Ping360Ping, TritechPing};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use super::pingviewer::{self, format_timestamp};
use super::v4log::{self, unix_to_delphi};
use crate::protocol::ping::DeviceData;
use crate::protocol::tritech::HeadData;
use crate::source::{Heading, Ping};

/// Raw Tritech serial bytes: one mtHeadData per ping (8-bit).
pub fn tritech(pings: &[Ping], c: f64, out: &mut impl Write) -> io::Result<()> {
    for p in pings {
        out.write_all(&HeadData::from_ping(p, c).encode())?;
    }
    Ok(())
}

/// Raw Ping protocol bytes: one device_data per ping.
pub fn ping_stream(pings: &[Ping], c: f64, out: &mut impl Write) -> io::Result<()> {
    for p in pings {
        out.write_all(&DeviceData::from_ping(p, c).encode())?;
    }
    Ok(())
}

/// A SeaNet V4LOG with a minimal settings block and an index; ping times are Unix seconds.
pub fn v4log(pings: &[Ping], c: f64, out: &mut impl Write) -> io::Result<()> {
    let reg = b"REGEDIT4\r\n\r\n[HKEY_LOCAL_MACHINE\\SOFTWARE\\sonarwall]\r\n\r\n";
    let data_offset = v4log::HEADER_LEN as u32 + reg.len() as u32;
    let mut records = Vec::new();
    let mut index = Vec::new();
    for p in pings {
        let pkt = HeadData::from_ping(p, c).encode();
        // Record: u16 length, f64 time, packet bytes 7, 8, 10 … end−1.
        let body: Vec<u8> = [&pkt[7..9], &pkt[10..pkt.len() - 1]].concat();
        index.push(data_offset + records.len() as u32);
        records.extend_from_slice(&((body.len() + 10) as u16).to_le_bytes());
        records.extend_from_slice(&unix_to_delphi(p.time_s).to_le_bytes());
        records.extend_from_slice(&body);
    }
    let index_offset = data_offset + records.len() as u32;
    let mut h = Vec::with_capacity(80);
    h.extend_from_slice(b"SeaNetV4 Log File V1");
    h.resize(31, b' ');
    h.push(0x1A);
    let end = index_offset + 4 * index.len() as u32;
    for v in [
        0x10,
        v4log::HEADER_LEN as u32,
        data_offset,
        pings.len() as u32,
        end,
        end,
        index_offset,
        end,
    ] {
        h.extend_from_slice(&v.to_le_bytes());
    }
    let t0 = pings.first().map(|p| p.time_s).unwrap_or(0.0);
    let t1 = pings.last().map(|p| p.time_s).unwrap_or(0.0);
    h.extend_from_slice(&unix_to_delphi(t0).to_le_bytes());
    h.extend_from_slice(&unix_to_delphi(t1).to_le_bytes());
    out.write_all(&h)?;
    out.write_all(reg)?;
    out.write_all(&records)?;
    for o in index {
        out.write_all(&o.to_le_bytes())?;
    }
    Ok(())
}

fn qstring(s: &str, out: &mut impl Write) -> io::Result<()> {
    let units: Vec<u8> = s.encode_utf16().flat_map(|u| u.to_be_bytes()).collect();
    out.write_all(&(units.len() as u32).to_be_bytes())?;
    out.write_all(&units)
}

/// A Ping Viewer `.bin` log; time stamps are seconds since the first ping.
pub fn ping_viewer(pings: &[Ping], c: f64, out: &mut impl Write) -> io::Result<()> {
    qstring(pingviewer::MAGIC, out)?;
    out.write_all(&1u32.to_be_bytes())?;
    for s in ["sonarwall", "", "", "", ""] {
        qstring(s, out)?;
    }
    out.write_all(&1u32.to_be_bytes())?;
    out.write_all(&2u32.to_be_bytes())?;
    let t0 = pings.first().map(|p| p.time_s).unwrap_or(0.0);
    for p in pings {
        qstring(&format_timestamp(p.time_s - t0), out)?;
        let m = DeviceData::from_ping(p, c).encode();
        out.write_all(&(m.len() as u32).to_be_bytes())?;
        out.write_all(&m)?;
    }
    Ok(())
}

/// A Girona dataset in `dir` named `{prefix}IS.log`, `{prefix}SETUP.log` and, with headings,
/// `{prefix}MTI.log`; returns the IS.log path. Pings must share one bin length.
pub fn girona(
    dir: &Path,
    prefix: &str,
    pings: &[Ping],
    headings: &[Heading],
) -> io::Result<PathBuf> {
    let bl = pings.first().map(|p| p.bin_length_m).unwrap_or(0.01);
    let step = pings
        .first()
        .and_then(|p| p.device.step_deg)
        .unwrap_or(1.8)
        .to_radians();
    let range = pings
        .first()
        .map(|p| p.intensities.len() as f64 * bl)
        .unwrap_or(0.0);
    let mut setup = std::fs::File::create(dir.join(format!("{prefix}SETUP.log")))?;
    writeln!(setup, "% range bin_length step_rad")?;
    writeln!(setup, "{range} {bl} {step}")?;
    let is_path = dir.join(format!("{prefix}IS.log"));
    let mut is = io::BufWriter::new(std::fs::File::create(&is_path)?);
    writeln!(is, "% unix_time sensor_time_ms head_angle_rad bins...")?;
    for p in pings {
        write!(
            is,
            "{} {} {}",
            p.time_s,
            (p.time_s * 1000.0).round(),
            p.head_angle_deg.to_radians()
        )?;
        for b in &p.intensities {
            write!(is, " {b}")?;
        }
        writeln!(is)?;
    }
    is.flush()?;
    if !headings.is_empty() {
        let mut m =
            io::BufWriter::new(std::fs::File::create(dir.join(format!("{prefix}MTI.log")))?);
        writeln!(m, "% unix_time roll pitch yaw")?;
        for h in headings {
            writeln!(m, "{} 0 0 {}", h.time_s, h.degrees)?;
        }
        m.flush()?;
    }
    Ok(is_path)
}
