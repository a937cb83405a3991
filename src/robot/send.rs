//! Sends a URScript program to a Universal Robots controller's secondary interface (TCP 30002):
//! connect with a timeout, wait for the controller's first state packet (a silent peer is not a
//! UR controller), then write the program with a write timeout.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream, ToSocketAddrs};
use std::time::Duration;

/// The UR secondary interface's port.
pub const UR_PORT: u16 = 30002;

/// Why the program did not reach the controller.
#[derive(Debug, thiserror::Error)]
pub enum SendError {
    #[error("'{0}' is not HOST or HOST:PORT")]
    Address(String),
    #[error("cannot connect to {addr}: {msg}")]
    Connect { addr: String, msg: String },
    #[error(
        "{addr} sent no robot state within {secs:.1} s: not a UR controller's secondary interface?"
    )]
    Silent { addr: String, secs: f64 },
    #[error("{addr} closed the connection {when}: not a UR controller's secondary interface?")]
    Closed { addr: String, when: &'static str },
    #[error("writing the program to {addr} failed: {msg}")]
    Write { addr: String, msg: String },
    #[error("{addr} {what} after the program was written: it may not have received it")]
    Unconfirmed { addr: String, what: String },
}

/// What a send achieved.
#[derive(Clone, Debug, PartialEq)]
pub struct Delivery {
    pub addr: String,
    /// Bytes written.
    pub bytes: usize,
    /// Bytes of robot state the controller sent after the program (it was alive to read it).
    pub state_after: usize,
}

/// Reads one whole state packet (4-byte big-endian length including the 5-byte header, 1-byte
/// type); `Ok(None)` when the peer closed first.
fn read_packet(s: &mut TcpStream) -> std::io::Result<Option<usize>> {
    let mut head = [0u8; 5];
    let mut got = 0;
    while got < head.len() {
        match s.read(&mut head[got..])? {
            0 => return Ok(None),
            n => got += n,
        }
    }
    let len = u32::from_be_bytes([head[0], head[1], head[2], head[3]]) as usize;
    // The rest of the packet (bounded: a state packet is a few kB).
    let mut left = len.saturating_sub(5).min(1 << 20);
    let mut buf = [0u8; 4096];
    while left > 0 {
        match s.read(&mut buf[..left.min(4096)])? {
            0 => return Ok(None),
            n => left -= n,
        }
    }
    Ok(Some(len.max(5)))
}

/// Resolves `HOST[:PORT]` (default port 30002; IPv6 literals as `[addr]:port` or bare).
pub fn resolve(spec: &str) -> Result<SocketAddr, SendError> {
    if let Ok(a) = spec.parse::<SocketAddr>() {
        return Ok(a);
    }
    let with_port = match spec.rsplit_once(':') {
        Some((h, p)) if !h.contains(':') && p.parse::<u16>().is_ok() => spec.to_string(),
        _ if spec.contains(':') => format!("[{spec}]:{UR_PORT}"),
        _ => format!("{spec}:{UR_PORT}"),
    };
    with_port
        .to_socket_addrs()
        .map_err(|_| SendError::Address(spec.into()))?
        .next()
        .ok_or_else(|| SendError::Address(spec.into()))
}

/// Sends `program` to `spec` (HOST[:PORT]); every step is bounded by `timeout`. The controller
/// must greet with a state packet first (a silent peer is not a UR controller), take the whole
/// program, and send state again afterwards (the secondary interface streams at 10 Hz): only
/// then is the program reported delivered.
pub fn send_ur(spec: &str, program: &str, timeout: Duration) -> Result<Delivery, SendError> {
    let addr = resolve(spec)?;
    let a = addr.to_string();
    let connect_err = |e: std::io::Error| SendError::Connect {
        addr: a.clone(),
        msg: e.to_string(),
    };
    let mut s = TcpStream::connect_timeout(&addr, timeout).map_err(connect_err)?;
    let _ = s.set_nodelay(true);
    s.set_read_timeout(Some(timeout)).map_err(connect_err)?;
    s.set_write_timeout(Some(timeout)).map_err(connect_err)?;
    let timed_out = |e: &std::io::Error| {
        matches!(
            e.kind(),
            std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
        )
    };
    match read_packet(&mut s) {
        Ok(Some(_)) => {}
        Ok(None) => {
            return Err(SendError::Closed {
                addr: a,
                when: "before sending any robot state",
            })
        }
        Err(e) if timed_out(&e) => {
            return Err(SendError::Silent {
                addr: a,
                secs: timeout.as_secs_f64(),
            })
        }
        Err(_) => {
            return Err(SendError::Closed {
                addr: a,
                when: "while sending its first robot state",
            })
        }
    }
    s.write_all(program.as_bytes())
        .and_then(|_| s.flush())
        .map_err(|e| SendError::Write {
            addr: a.clone(),
            msg: e.to_string(),
        })?;
    // The controller is alive to read it only if it goes on talking.
    let after = match read_packet(&mut s) {
        Ok(Some(n)) => n,
        Ok(None) => {
            return Err(SendError::Unconfirmed {
                addr: a,
                what: "closed the connection".into(),
            })
        }
        Err(e) if timed_out(&e) => {
            return Err(SendError::Unconfirmed {
                addr: a,
                what: format!("sent no robot state within {:.1} s", timeout.as_secs_f64()),
            })
        }
        Err(e) => {
            return Err(SendError::Unconfirmed {
                addr: a,
                what: format!("broke the connection ({e})"),
            })
        }
    };
    let _ = s.shutdown(std::net::Shutdown::Write);
    Ok(Delivery {
        addr: a,
        bytes: program.len(),
        state_after: after,
    })
}
