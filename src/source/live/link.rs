//! The byte link to a live sonar: a serial port, a UDP peer (a Ping360 behind BlueOS's bridge,
//! an Ethernet Ping360) or a TCP stream (a serial device server such as ser2net or a Moxa
//! NPort). The reader thread treats all three alike: read with a short timeout, write replies.
//!
//! A UDP link binds the interface that routes to the sonar and is connected to it, so only the
//! sonar's datagrams are received; nothing listens for anyone else.

use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpStream, ToSocketAddrs, UdpSocket};
use std::time::Duration;

/// How long a read waits before the reader looks at its timers again.
pub const READ_TIMEOUT: Duration = Duration::from_millis(20);
/// How long opening a TCP connection may take.
const CONNECT_TIMEOUT: Duration = Duration::from_secs(2);

/// Where a sonar is, as given on the command line or in the console's source field.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Transport {
    /// A serial device path.
    Serial(String),
    /// `udp://HOST:PORT`.
    Udp(String),
    /// `tcp://HOST:PORT`.
    Tcp(String),
}

/// The `HOST:PORT` of a `udp://HOST:PORT` address: the one reading of the scheme, shared by the
/// sonar link, the heading input and the controller.
pub fn udp_peer(spec: &str) -> Option<&str> {
    spec.strip_prefix("udp://")
}

impl Transport {
    /// Reads `udp://…`, `tcp://…` or a serial path.
    pub fn parse(spec: &str) -> Self {
        if let Some(a) = udp_peer(spec) {
            Self::Udp(a.to_string())
        } else if let Some(a) = spec.strip_prefix("tcp://") {
            Self::Tcp(a.to_string())
        } else {
            Self::Serial(spec.to_string())
        }
    }

    /// True for a UDP peer (which needs keep-alives and sends nothing until asked).
    pub fn is_udp(&self) -> bool {
        matches!(self, Self::Udp(_))
    }
}

/// An open link.
pub enum Link {
    /// A serial port.
    Serial(Box<dyn serialport::SerialPort>),
    /// A UDP socket connected to the sonar.
    Udp(UdpSocket),
    /// A TCP connection.
    Tcp(TcpStream),
}

fn resolve(addr: &str) -> io::Result<SocketAddr> {
    addr.to_socket_addrs()?.next().ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{addr}: expected HOST:PORT"),
        )
    })
}

/// The local address on the interface the system routes `to` through, any port.
pub fn local_for(to: SocketAddr) -> SocketAddr {
    let any: SocketAddr = if to.is_ipv6() {
        (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
    } else {
        (std::net::Ipv4Addr::UNSPECIFIED, 0).into()
    };
    // Connecting a UDP socket sends nothing; it only asks the routing table.
    let ip = UdpSocket::bind(any)
        .and_then(|s| s.connect(to).and_then(|_| s.local_addr()))
        .map(|a| a.ip())
        .unwrap_or(any.ip());
    SocketAddr::new(ip, 0)
}

impl Link {
    /// Opens the link `spec` describes (`baud` matters for serial ports only).
    pub fn open(spec: &str, baud: u32) -> io::Result<Self> {
        match Transport::parse(spec) {
            Transport::Serial(path) => serialport::new(&path, baud)
                .timeout(READ_TIMEOUT)
                .open()
                .map(Link::Serial)
                .map_err(io::Error::other),
            Transport::Udp(addr) => {
                let to = resolve(&addr)?;
                let s = UdpSocket::bind(local_for(to))?;
                s.connect(to)?;
                s.set_read_timeout(Some(READ_TIMEOUT))?;
                Ok(Link::Udp(s))
            }
            Transport::Tcp(addr) => {
                let to = resolve(&addr)?;
                let s = TcpStream::connect_timeout(&to, CONNECT_TIMEOUT)?;
                s.set_read_timeout(Some(READ_TIMEOUT))?;
                s.set_nodelay(true)?;
                Ok(Link::Tcp(s))
            }
        }
    }
}

impl Link {
    /// How long a read waits for data (the reader shortens it while a reply waits to go).
    pub fn set_read_timeout(&mut self, d: Duration) -> io::Result<()> {
        match self {
            Link::Serial(p) => p.set_timeout(d).map_err(io::Error::other),
            Link::Udp(s) => s.set_read_timeout(Some(d)),
            Link::Tcp(s) => s.set_read_timeout(Some(d)),
        }
    }
}

/// True for the errors a read timeout gives (they differ by platform and link).
pub fn is_timeout(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted
    )
}

impl Read for Link {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        match self {
            Link::Serial(p) => p.read(buf),
            Link::Udp(s) => s.recv(buf),
            Link::Tcp(s) => match s.read(buf) {
                // The server closed the connection: a reconnect, not an empty read.
                Ok(0) if !buf.is_empty() => Err(io::Error::new(
                    io::ErrorKind::UnexpectedEof,
                    "the server closed the connection",
                )),
                r => r,
            },
        }
    }
}

impl Write for Link {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self {
            Link::Serial(p) => p.write(buf),
            // One datagram per write: replies are whole messages.
            Link::Udp(s) => s.send(buf),
            Link::Tcp(s) => s.write(buf),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        match self {
            Link::Serial(p) => p.flush(),
            Link::Udp(_) => Ok(()),
            Link::Tcp(s) => s.flush(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_name_their_transport() {
        assert_eq!(
            Transport::parse("/dev/ttyUSB0"),
            Transport::Serial("/dev/ttyUSB0".into())
        );
        assert_eq!(
            Transport::parse("udp://192.168.2.2:9092"),
            Transport::Udp("192.168.2.2:9092".into())
        );
        assert_eq!(
            Transport::parse("tcp://10.0.0.5:4001"),
            Transport::Tcp("10.0.0.5:4001".into())
        );
    }

    #[test]
    fn a_udp_link_talks_only_to_its_peer_on_loopback() {
        let peer = UdpSocket::bind("127.0.0.1:0").expect("peer");
        let other = UdpSocket::bind("127.0.0.1:0").expect("other");
        let mut link =
            Link::open(&format!("udp://{}", peer.local_addr().expect("addr")), 0).expect("open");
        link.write_all(b"hello").expect("send");
        let mut buf = [0u8; 16];
        let (n, from) = peer.recv_from(&mut buf).expect("recv");
        assert_eq!(&buf[..n], b"hello");
        assert!(from.ip().is_loopback(), "bound on loopback: {from}");
        other.send_to(b"intruder", from).expect("send");
        peer.send_to(b"reply", from).expect("send");
        let n = link.read(&mut buf).expect("read");
        assert_eq!(
            &buf[..n],
            b"reply",
            "datagrams from others are not received"
        );
    }
}
