//! The simulator on the wire: every ping is encoded in the scene's protocol and decoded back by
//! the same decoder a real sonar's bytes go through, and the shipped scenes by name.

use super::{EchoModel, Scene, Simulator};
use crate::protocol::ping::DeviceData;
use crate::protocol::tritech::HeadData;
use crate::source::WireProtocol;
use crate::source::file::ReadOptions;
use crate::source::file::ping_stream::PingPings;
use crate::source::file::tritech_raw::TritechPings;
use crate::source::wire::{Ping360Ping, TritechPing};
use crate::source::{Event, Ping};

/// The shipped scenes: (name, TOML text).
pub const SCENES: [(&str, &str); 4] = [
    ("pool", include_str!("../../../assets/scenes/pool.toml")),
    (
        "cistern",
        include_str!("../../../assets/scenes/cistern.toml"),
    ),
    ("tunnel", include_str!("../../../assets/scenes/tunnel.toml")),
    ("well", include_str!("../../../assets/scenes/well.toml")),
];

/// A shipped scene by name, or a scene file by path.
pub fn load_scene(name_or_path: &str) -> Result<Scene, String> {
    if let Some((_, text)) = SCENES.iter().find(|(n, _)| *n == name_or_path) {
        return Scene::from_toml(text).map_err(|e| format!("scene {name_or_path}: {e}"));
    }
    let text = std::fs::read_to_string(name_or_path).map_err(|e| {
        let names: Vec<&str> = SCENES.iter().map(|(n, _)| *n).collect();
        format!("{name_or_path}: {e} (shipped scenes: {})", names.join(", "))
    })?;
    Scene::from_toml(&text).map_err(|e| format!("{name_or_path}: {e}"))
}

/// The wire bytes of a simulated ping in `protocol`.
pub fn encode(p: &Ping, protocol: WireProtocol) -> Vec<u8> {
    match protocol {
        WireProtocol::Tritech => HeadData::from_ping(p, 1500.0).encode(),
        WireProtocol::Ping360 => DeviceData::from_ping(p, 1500.0).encode(),
    }
}

/// Simulator events with every ping passed through its protocol's encoder and decoder.
pub struct WireSimulator {
    sim: Simulator,
    protocol: WireProtocol,
    wire: WireDecoder,
}

impl WireSimulator {
    /// A simulator of `scene` speaking the scene's protocol.
    pub fn new(scene: Scene, model: EchoModel, seed: u64) -> Self {
        let protocol = scene.sonar.protocol;
        Self {
            sim: Simulator::new(scene, model, seed),
            protocol,
            wire: WireDecoder::new(protocol),
        }
    }
}

/// Decodes the wire bytes of simulated pings as a recording's replay does (the pings the
/// extraction of a simulated recording sees).
pub struct WireDecoder {
    protocol: WireProtocol,
    tritech: TritechPings,
    ping: PingPings,
}

impl WireDecoder {
    /// A decoder for `protocol` with default read options.
    pub fn new(protocol: WireProtocol) -> Self {
        let opts = ReadOptions::default();
        Self {
            protocol,
            tritech: TritechPings::new(&opts),
            ping: PingPings::new(&opts),
        }
    }

    /// Decodes wire bytes of one simulated ping, stamping it with `time_s`.
    pub fn decode(&mut self, bytes: Vec<u8>, time_s: f64) -> Option<Event> {
        match self.protocol {
            WireProtocol::Tritech => {
                let mut f = crate::protocol::tritech::Framer::new();
                f.push(&bytes);
                let p = f.finish()?;
                self.tritech.event(&p, Some(time_s))
            }
            WireProtocol::Ping360 => {
                let mut f = crate::protocol::ping::Framer::new();
                f.push(&bytes);
                let fr = f.finish()?;
                self.ping.event(&fr, Some(time_s), 0)
            }
        }
    }
}

impl Iterator for WireSimulator {
    type Item = Event;
    fn next(&mut self) -> Option<Event> {
        loop {
            match self.sim.next()? {
                Event::Ping(p) => {
                    let bytes = encode(&p, self.protocol);
                    if let Some(e) = self.wire.decode(bytes, p.time_s) {
                        return Some(e);
                    }
                }
                h => return Some(h),
            }
        }
    }
}
