//! The Ethernet Ping360's discovery exchange (Blue Robotics "Ping360 communications protocol"):
//! the host sends the ASCII datagram `Discovery` to UDP port 30303 and each Ping360 answers with
//! five CR-LF lines, e.g. `SONAR PING360  \r\nBlue Robotics\r\nMAC Address:- 54-10-EC-79-7D-C5\r\n
//! IP Address:- 192.168.000.111\r\n`. The sonar itself then speaks the Ping protocol on UDP
//! [`DATA_PORT`].

use std::net::Ipv4Addr;

/// The port discovery requests go to.
pub const DISCOVERY_PORT: u16 = 30303;
/// The port an Ethernet Ping360 takes Ping protocol messages on.
pub const DATA_PORT: u16 = 12345;
/// Longest reply accepted (the real one is about 90 bytes).
const MAX_REPLY: usize = 512;

/// The discovery request.
pub fn request() -> &'static [u8] {
    b"Discovery"
}

/// One sonar's answer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DiscoveryReply {
    /// Device name as sent (e.g. `SONAR PING360`).
    pub device: String,
    /// Maker (e.g. `Blue Robotics`).
    pub organization: String,
    /// MAC address, `54-10-EC-79-7D-C5` as sent.
    pub mac: String,
    /// The sonar's address (leading zeros of the reply removed).
    pub ip: Ipv4Addr,
}

impl DiscoveryReply {
    /// Parses a reply; None when it is not one (wrong line count, no address).
    pub fn decode(bytes: &[u8]) -> Option<Self> {
        if bytes.len() > MAX_REPLY {
            return None;
        }
        let text = std::str::from_utf8(bytes).ok()?;
        let lines: Vec<&str> = text.split("\r\n").map(str::trim).collect();
        // Four lines and the empty remainder after the last CR-LF.
        if lines.len() != 5 || !lines[4].is_empty() {
            return None;
        }
        let value = |l: &str| l.split_once(":-").map(|(_, v)| v.trim().to_string());
        let mac = value(lines[2])?;
        let ip = parse_padded_ip(&value(lines[3])?)?;
        Some(Self {
            device: lines[0].to_string(),
            organization: lines[1].to_string(),
            mac,
            ip,
        })
    }

    /// The reply as a sonar sends it (for fakes and tests).
    pub fn encode(&self) -> Vec<u8> {
        let o = self.ip.octets();
        format!(
            "{}  \r\n{}\r\nMAC Address:- {}\r\nIP Address:- {:03}.{:03}.{:03}.{:03}\r\n",
            self.device, self.organization, self.mac, o[0], o[1], o[2], o[3]
        )
        .into_bytes()
    }
}

/// `192.168.000.111` → 192.168.0.111 (the reply pads each octet to three digits, which
/// [`Ipv4Addr`]'s parser rejects).
fn parse_padded_ip(s: &str) -> Option<Ipv4Addr> {
    let mut octets = [0u8; 4];
    let mut parts = s.split('.');
    for o in &mut octets {
        let p = parts.next()?;
        if p.is_empty() || p.len() > 3 || !p.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
        *o = p.parse().ok()?;
    }
    parts.next().is_none().then(|| Ipv4Addr::from(octets))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_manual_s_example_reply_decodes_and_round_trips() {
        let r = b"SONAR PING360  \r\nBlue Robotics\r\nMAC Address:- 54-10-EC-79-7D-C5\r\nIP Address:- 192.168.000.111\r\n";
        let d = DiscoveryReply::decode(r).expect("a reply");
        assert_eq!(d.device, "SONAR PING360");
        assert_eq!(d.organization, "Blue Robotics");
        assert_eq!(d.mac, "54-10-EC-79-7D-C5");
        assert_eq!(d.ip, Ipv4Addr::new(192, 168, 0, 111));
        assert_eq!(DiscoveryReply::decode(&d.encode()), Some(d));
    }

    #[test]
    fn other_datagrams_are_not_replies() {
        for bad in [
            &b"Discovery"[..],
            b"SONAR PING360\r\nBlue Robotics\r\nMAC Address:- x\r\n",
            b"SONAR\r\nBR\r\nMAC Address:- x\r\nIP Address:- 192.168.0.300\r\n",
            b"SONAR\r\nBR\r\nMAC Address:- x\r\nIP Address:- 1.2.3\r\n",
            b"SONAR\r\nBR\r\nMAC Address:- x\r\nIP Address:- 1.2.3.4.5\r\n",
            &[0xFFu8; 40][..],
        ] {
            assert_eq!(DiscoveryReply::decode(bad), None, "{bad:?}");
        }
    }
}
