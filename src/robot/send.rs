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
    #[error("writing the program to {addr} failed: {msg}")]
    Write { addr: String, msg: String },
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

/// Sends `program` to `spec` (HOST[:PORT]); every step is bounded by `timeout`.
pub fn send_ur(spec: &str, program: &str, timeout: Duration) -> Result<(), SendError> {
    let addr = resolve(spec)?;
    let a = addr.to_string();
    let mut s = TcpStream::connect_timeout(&addr, timeout).map_err(|e| SendError::Connect {
        addr: a.clone(),
        msg: e.to_string(),
    })?;
    let _ = s.set_nodelay(true);
    s.set_read_timeout(Some(timeout))
        .map_err(|e| SendError::Connect {
            addr: a.clone(),
            msg: e.to_string(),
        })?;
    s.set_write_timeout(Some(timeout))
        .map_err(|e| SendError::Connect {
            addr: a.clone(),
            msg: e.to_string(),
        })?;
    // The controller greets with a packet: 4-byte big-endian length, 1-byte message type.
    let mut head = [0u8; 5];
    let mut got = 0;
    while got < head.len() {
        match s.read(&mut head[got..]) {
            Ok(0) => {
                return Err(SendError::Silent {
                    addr: a,
                    secs: timeout.as_secs_f64(),
                })
            }
            Ok(n) => got += n,
            Err(_) => {
                return Err(SendError::Silent {
                    addr: a,
                    secs: timeout.as_secs_f64(),
                })
            }
        }
    }
    s.write_all(program.as_bytes())
        .map_err(|e| SendError::Write {
            addr: a.clone(),
            msg: e.to_string(),
        })?;
    s.flush().map_err(|e| SendError::Write {
        addr: a.clone(),
        msg: e.to_string(),
    })?;
    let _ = s.shutdown(std::net::Shutdown::Write);
    Ok(())
}
