//! The firmware under QEMU: the process, its serial port on stdin/stdout, frames in both directions.

use std::io::{Read, Write};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::time::{Duration, Instant};

use hil_proto::{Deframer, FromFirmware, LinkError, MAX_FRAME};

/// A running QEMU with the firmware.
pub struct Qemu {
    child: Child,
    stdin: ChildStdin,
    bytes: Receiver<u8>,
    deframer: Deframer,
}

/// What can go wrong on the host side of the link.
#[derive(Debug)]
pub enum QemuError {
    /// QEMU did not start.
    Spawn(std::io::Error),
    /// Writing to QEMU failed.
    Io(std::io::Error),
    /// No frame within the timeout.
    Timeout,
    /// QEMU closed its serial port.
    Closed,
    /// A frame from the firmware failed its checks.
    Link(LinkError),
}

impl std::error::Error for QemuError {}

impl std::fmt::Display for QemuError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            QemuError::Spawn(e) => write!(f, "starting qemu-system-arm: {e}"),
            QemuError::Io(e) => write!(f, "writing to qemu: {e}"),
            QemuError::Timeout => f.write_str("no answer from the firmware"),
            QemuError::Closed => f.write_str("qemu exited"),
            QemuError::Link(e) => write!(f, "bad frame from the firmware: {e:?}"),
        }
    }
}

impl Qemu {
    /// Starts `qemu-system-arm` on `elf` for `machine` (mps2-an386 or netduinoplus2, Cortex-M4,
    /// `-icount shift=0`, its first serial port on stdio).
    pub fn start(elf: &std::path::Path, machine: &str) -> Result<Self, QemuError> {
        let mut child = Command::new("qemu-system-arm")
            .args(["-machine", machine, "-cpu", "cortex-m4"])
            .args(["-display", "none", "-monitor", "none", "-serial", "stdio"])
            .args(["-semihosting-config", "enable=on,target=native"])
            .args(["-icount", "shift=0", "-kernel"])
            .arg(elf)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .map_err(QemuError::Spawn)?;
        let stdin = child.stdin.take().ok_or(QemuError::Closed)?;
        let mut stdout = child.stdout.take().ok_or(QemuError::Closed)?;
        let (tx, bytes) = channel();
        std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            while let Ok(n) = stdout.read(&mut buf) {
                if n == 0 || buf[..n].iter().any(|&b| tx.send(b).is_err()) {
                    break;
                }
            }
        });
        Ok(Self {
            child,
            stdin,
            bytes,
            deframer: Deframer::new(),
        })
    }

    /// Sends raw bytes (a frame, or a deliberately broken one).
    pub fn send_raw(&mut self, bytes: &[u8]) -> Result<(), QemuError> {
        self.stdin.write_all(bytes).map_err(QemuError::Io)?;
        self.stdin.flush().map_err(QemuError::Io)
    }

    /// Encodes and sends `message`; returns the frame's bytes.
    pub fn send(&mut self, message: &hil_proto::ToFirmware) -> Result<Vec<u8>, QemuError> {
        let mut buf = [0u8; MAX_FRAME];
        let n = hil_proto::encode(message, &mut buf).map_err(QemuError::Link)?;
        self.send_raw(&buf[..n])?;
        Ok(buf[..n].to_vec())
    }

    /// The next message from the firmware, waiting at most `timeout`.
    pub fn receive(&mut self, timeout: Duration) -> Result<FromFirmware, QemuError> {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let byte = match self.bytes.recv_timeout(left) {
                Ok(b) => b,
                Err(RecvTimeoutError::Timeout) => return Err(QemuError::Timeout),
                Err(RecvTimeoutError::Disconnected) => return Err(QemuError::Closed),
            };
            match self.deframer.push(byte) {
                Ok(Some(frame)) => return hil_proto::decode(frame).map_err(QemuError::Link),
                Ok(None) => {}
                Err(e) => return Err(QemuError::Link(e)),
            }
        }
    }
}

impl Drop for Qemu {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
