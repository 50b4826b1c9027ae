//! The link: a `mavlink` connection (URL as the crate writes it: `udpin:0.0.0.0:14540`,
//! `udpout:...`, `tcpout:...`, `serial:/dev/ttyACM0:921600`), a receiver thread that stamps
//! each message and checks its signature, and a sender that signs what it sends.
//!
//! Signing is done here, not by the connection, so that every dropped message is counted:
//! with a key, an unsigned or wrongly signed incoming message is dropped and counted, every
//! outgoing message is signed (MAVLink 2 signing, link id 0).

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, TrySendError};
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use mavlink::dialects::common::MavMessage;
use mavlink::{
    MAVLinkMessageRaw, MAVLinkV2MessageRaw, MavConnection, MavHeader, MavlinkVersion, Message, SigningConfig,
    SigningData,
};

/// Messages waiting for the control loop at most (older ones are dropped and counted).
const QUEUE_LEN: usize = 512;

/// A received message, stamped on arrival.
#[derive(Debug, Clone)]
pub struct Received {
    /// Sender's header.
    pub header: MavHeader,
    /// The message.
    pub msg: MavMessage,
    /// Arrival time.
    pub at: Instant,
}

/// Counters of the receiver thread.
#[derive(Debug, Default)]
pub struct LinkCounters {
    /// Dropped for a missing or wrong signature.
    pub signing_drops: AtomicU64,
    /// Dropped because the control loop did not keep up.
    pub queue_drops: AtomicU64,
    /// Frames that did not parse (unknown id, bad field).
    pub parse_errors: AtomicU64,
}

/// Parses a signing key file: 64 hex characters (surrounding white space allowed).
pub fn parse_key(text: &str) -> anyhow::Result<[u8; 32]> {
    let hex = text.trim();
    if hex.len() != 64 || !hex.bytes().all(|b| b.is_ascii_hexdigit()) {
        anyhow::bail!(
            "signing key: must be 64 hex characters, got {} characters",
            hex.len()
        );
    }
    let mut key = [0u8; 32];
    for (i, k) in key.iter_mut().enumerate() {
        *k = u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).context("signing key")?;
    }
    Ok(key)
}

/// The link to the flight controller.
pub struct Link {
    conn: Arc<dyn MavConnection<MavMessage> + Send + Sync>,
    signing: Option<Arc<SigningData>>,
    rx: Receiver<Received>,
    counters: Arc<LinkCounters>,
    header: MavHeader,
    send_errors: u64,
    raw: MAVLinkV2MessageRaw,
}

impl Link {
    /// Opens `url` and starts the receiver thread (it ends with the process or when
    /// `stop` is set and a message or a read time-out arrives).
    pub fn open(
        url: &str,
        key: Option<[u8; 32]>,
        system_id: u8,
        component_id: u8,
        stop: Arc<AtomicBool>,
    ) -> anyhow::Result<Self> {
        let conn =
            mavlink::connect::<MavMessage>(url).with_context(|| format!("opening MAVLink link `{url}`"))?;
        let mut conn = conn;
        conn.set_protocol_version(MavlinkVersion::V2);
        conn.set_allow_recv_any_version(true);
        let conn: Arc<dyn MavConnection<MavMessage> + Send + Sync> = Arc::new(conn);
        let signing = key.map(|k| Arc::new(SigningData::from_config(SigningConfig::new(k, 0, true, false))));
        let counters = Arc::new(LinkCounters::default());
        let (tx, rx) = sync_channel(QUEUE_LEN);
        {
            let conn = conn.clone();
            let signing = signing.clone();
            let counters = counters.clone();
            std::thread::Builder::new()
                .name("mavlink-rx".into())
                .spawn(move || receive_loop(conn.as_ref(), signing.as_deref(), &counters, &tx, &stop))
                .context("starting the MAVLink receiver thread")?;
        }
        Ok(Link {
            conn,
            signing,
            rx,
            counters,
            header: MavHeader {
                system_id: u32::from(system_id),
                component_id,
                sequence: 0,
            },
            send_errors: 0,
            raw: MAVLinkV2MessageRaw::new(),
        })
    }

    /// The next received message, if any (never blocks).
    pub fn try_recv(&self) -> Option<Received> {
        self.rx.try_recv().ok()
    }

    /// The receiver's counters.
    pub fn counters(&self) -> &LinkCounters {
        &self.counters
    }

    /// Messages that could not be sent (no peer yet on `udpin`, a full serial buffer).
    pub fn send_errors(&self) -> u64 {
        self.send_errors
    }

    /// Sends one message (signed with a key).
    pub fn send(&mut self, msg: &MavMessage) {
        let ok = match &self.signing {
            Some(signing) => {
                self.raw.serialize_message_for_signing(self.header, msg);
                signing.sign_message(&mut self.raw);
                self.header.sequence = self.header.sequence.wrapping_add(1);
                self.conn.send_raw(&MAVLinkMessageRaw::V2(self.raw)).is_ok()
            }
            None => self.conn.send(&self.header, msg).is_ok(),
        };
        if !ok {
            self.send_errors += 1;
        }
    }
}

fn receive_loop(
    conn: &(dyn MavConnection<MavMessage> + Send + Sync),
    signing: Option<&SigningData>,
    counters: &LinkCounters,
    tx: &std::sync::mpsc::SyncSender<Received>,
    stop: &AtomicBool,
) {
    while !stop.load(Ordering::Relaxed) {
        let raw = match conn.recv_raw() {
            Ok(raw) => raw,
            Err(mavlink::error::MessageReadError::Io(e)) => {
                if !matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock
                        | std::io::ErrorKind::TimedOut
                        | std::io::ErrorKind::Interrupted
                ) {
                    // a closed TCP peer or an unplugged serial port: try again shortly
                    std::thread::sleep(std::time::Duration::from_millis(20));
                }
                continue;
            }
            Err(_) => {
                counters.parse_errors.fetch_add(1, Ordering::Relaxed);
                continue;
            }
        };
        let at = Instant::now();
        let (version, header, id, payload) = match &raw {
            MAVLinkMessageRaw::V1(m) => {
                if signing.is_some() {
                    counters.signing_drops.fetch_add(1, Ordering::Relaxed);
                    continue;
                }
                (
                    MavlinkVersion::V1,
                    MavHeader {
                        system_id: u32::from(m.system_id()),
                        component_id: m.component_id(),
                        sequence: m.sequence(),
                    },
                    u32::from(m.message_id()),
                    m.payload(),
                )
            }
            MAVLinkMessageRaw::V2(m) => {
                if let Some(s) = signing {
                    if !s.verify_signature(m) {
                        counters.signing_drops.fetch_add(1, Ordering::Relaxed);
                        continue;
                    }
                }
                (
                    MavlinkVersion::V2,
                    MavHeader {
                        system_id: m.system_id(),
                        component_id: m.component_id(),
                        sequence: m.sequence(),
                    },
                    m.message_id(),
                    m.payload(),
                )
            }
        };
        let msg = match MavMessage::parse(version, id, payload) {
            Ok(msg) => msg,
            Err(_) => {
                counters.parse_errors.fetch_add(1, Ordering::Relaxed);
                continue;
            }
        };
        match tx.try_send(Received { header, msg, at }) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => {
                counters.queue_drops.fetch_add(1, Ordering::Relaxed);
            }
            Err(TrySendError::Disconnected(_)) => return,
        }
    }
}
