//! Finding Ethernet Ping360s: one discovery datagram to an address (the broadcast address of
//! the boat's network, or one sonar's), then the replies that arrive within a wait. Sent only
//! when the operator asks (`ports --discover`, the console's Discover button).

use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::time::{Duration, Instant};

use crate::protocol::ping360_discovery::{DATA_PORT, DISCOVERY_PORT, DiscoveryReply, request};

/// Where discovery goes when no address is given: the limited broadcast address.
pub const DEFAULT_DISCOVERY: &str = "255.255.255.255:30303";
/// Most sonars listed: more than any boat carries.
pub const MAX_FOUND: usize = 64;
/// How long replies are awaited.
pub const DISCOVERY_WAIT: Duration = Duration::from_millis(1500);

/// A Ping360 that answered.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FoundPing360 {
    /// What it said.
    pub reply: DiscoveryReply,
    /// Where the reply came from.
    pub from: SocketAddr,
}

impl FoundPing360 {
    /// The source string that connects to it (`udp://IP:12345`): the address the reply came
    /// from (the one known to answer), not the one its body claims.
    pub fn source(&self) -> String {
        format!("udp://{}:{DATA_PORT}", self.from.ip())
    }

    /// The address the reply's body names, when it is a plausible unicast one and not the
    /// sender's (a sonar behind a NAT, or a confused one): said beside it, never used.
    pub fn claimed(&self) -> Option<std::net::Ipv4Addr> {
        let ip = self.reply.ip;
        let plausible = !(ip.is_unspecified() || ip.is_broadcast() || ip.is_multicast())
            && ip.octets()[3] != 255;
        (plausible && std::net::IpAddr::V4(ip) != self.from.ip()).then_some(ip)
    }
}

impl std::fmt::Display for FoundPing360 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}  {} ({}, MAC {})",
            self.source(),
            self.reply.device,
            self.reply.organization,
            self.reply.mac
        )?;
        match self.claimed() {
            Some(ip) => write!(f, " (its reply names {ip})"),
            None => Ok(()),
        }
    }
}

/// Sends the discovery datagram to `addr` (`HOST` or `HOST:PORT`, port 30303 when left out) and
/// collects the distinct replies for `wait`. Datagrams that are not replies are ignored.
pub fn discover(addr: &str, wait: Duration) -> Result<Vec<FoundPing360>, String> {
    let with_port = if addr
        .rsplit_once(':')
        .is_some_and(|(_, p)| p.parse::<u16>().is_ok())
    {
        addr.to_string()
    } else {
        format!("{addr}:{DISCOVERY_PORT}")
    };
    let to = with_port
        .to_socket_addrs()
        .map_err(|e| format!("{addr}: {e}"))?
        .next()
        .ok_or_else(|| format!("{addr}: no address"))?;
    let broadcast =
        matches!(to, SocketAddr::V4(a) if a.ip().is_broadcast() || a.ip().octets()[3] == 255);
    let local = if broadcast {
        SocketAddr::from(([0, 0, 0, 0], 0))
    } else {
        super::link::local_for(to)
    };
    let sock = UdpSocket::bind(local).map_err(|e| format!("{addr}: {e}"))?;
    sock.set_broadcast(broadcast)
        .map_err(|e| format!("{addr}: {e}"))?;
    sock.send_to(request(), to)
        .map_err(|e| format!("{addr}: {e}"))?;
    let mut found: Vec<FoundPing360> = Vec::new();
    let mut buf = [0u8; 1024];
    let end = Instant::now() + wait;
    loop {
        let left = end.saturating_duration_since(Instant::now());
        if left.is_zero() {
            break;
        }
        sock.set_read_timeout(Some(left))
            .map_err(|e| format!("{addr}: {e}"))?;
        let Ok((n, from)) = sock.recv_from(&mut buf) else {
            break;
        };
        // A reply from a broadcast or unspecified address is no sonar to connect to.
        let sender_ok = match from.ip() {
            std::net::IpAddr::V4(ip) => {
                !(ip.is_unspecified() || ip.is_broadcast() || ip.is_multicast())
            }
            std::net::IpAddr::V6(ip) => !(ip.is_unspecified() || ip.is_multicast()),
        };
        // One entry per sender (its address is what a source connects to): a host that
        // answers again and again, or with another body each time, is listed once, with its
        // first reply.
        if sender_ok
            && let Some(reply) = DiscoveryReply::decode(&buf[..n])
            && !found.iter().any(|f| f.from.ip() == from.ip())
            && found.len() < MAX_FOUND
        {
            found.push(FoundPing360 { reply, from });
        }
    }
    Ok(found)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::net::Ipv4Addr;

    #[test]
    fn a_loopback_fake_answers_and_is_listed_once() {
        let fake = UdpSocket::bind("127.0.0.1:0").expect("fake");
        let addr = fake.local_addr().expect("addr");
        let t = std::thread::spawn(move || {
            let mut buf = [0u8; 64];
            let _ = fake.set_read_timeout(Some(Duration::from_secs(5)));
            let Ok((n, from)) = fake.recv_from(&mut buf) else {
                return false;
            };
            let reply = DiscoveryReply {
                device: "SONAR PING360".into(),
                organization: "Blue Robotics".into(),
                mac: "54-10-EC-79-7D-C5".into(),
                ip: Ipv4Addr::new(127, 0, 0, 1),
            };
            // Noise, the reply, and the reply again: listed once.
            let _ = fake.send_to(b"hello", from);
            let _ = fake.send_to(&reply.encode(), from);
            let _ = fake.send_to(&reply.encode(), from);
            &buf[..n] == b"Discovery"
        });
        let found = discover(&addr.to_string(), Duration::from_millis(800)).expect("discover");
        assert!(t.join().unwrap_or(false), "the fake got the request");
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!(found[0].source(), "udp://127.0.0.1:12345");
        assert_eq!(found[0].from, addr);
        assert_eq!(found[0].claimed(), None);
    }

    #[test]
    fn a_host_spamming_replies_each_with_another_body_is_listed_once() {
        let fake = UdpSocket::bind("127.0.0.1:0").expect("fake");
        let addr = fake.local_addr().expect("addr");
        let t = std::thread::spawn(move || {
            let mut buf = [0u8; 64];
            let _ = fake.set_read_timeout(Some(Duration::from_secs(5)));
            let Ok((_, from)) = fake.recv_from(&mut buf) else {
                return;
            };
            for k in 0..2000u32 {
                let reply = DiscoveryReply {
                    device: format!("SONAR PING360 #{k}"),
                    organization: "Blue Robotics".into(),
                    mac: format!("54-10-EC-79-{:02X}-{:02X}", k >> 8, k & 0xFF),
                    ip: Ipv4Addr::new(127, 0, 0, 1),
                };
                let _ = fake.send_to(&reply.encode(), from);
            }
        });
        let found = discover(&addr.to_string(), Duration::from_millis(800)).expect("discover");
        let _ = t.join();
        assert_eq!(found.len(), 1, "{} entries", found.len());
        assert_eq!(found[0].reply.device, "SONAR PING360 #0");
    }

    #[test]
    fn the_sender_is_listed_and_a_different_address_in_the_body_only_said() {
        let reply = |ip| FoundPing360 {
            reply: DiscoveryReply {
                device: "SONAR PING360".into(),
                organization: "Blue Robotics".into(),
                mac: "54-10-EC-79-7D-C5".into(),
                ip,
            },
            from: "127.0.0.1:30303".parse().expect("addr"),
        };
        let f = reply(Ipv4Addr::new(10, 0, 0, 9));
        assert_eq!(f.source(), "udp://127.0.0.1:12345");
        assert!(f.to_string().ends_with("(its reply names 10.0.0.9)"), "{f}");
        for absurd in [
            Ipv4Addr::BROADCAST,
            Ipv4Addr::UNSPECIFIED,
            Ipv4Addr::new(192, 168, 2, 255),
        ] {
            let f = reply(absurd);
            assert_eq!(f.claimed(), None, "{absurd}");
            assert_eq!(f.source(), "udp://127.0.0.1:12345");
        }
    }
}
