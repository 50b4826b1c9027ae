//! MAVLink into the onboard core, as `subt fly` receives it: arbitrary bytes read as a frame
//! stream (`MavlinkReader`, CRC-checked) or as one message payload of a message the core
//! uses (`Message::parse`, which skips the CRC so the fields themselves are fuzzed), each
//! message through `subt_mavlink::codec::{feed, mission_event, armed_and_offboard}`, steps
//! in between: no panic, every command finite and inside the OCP's box.
#![no_main]

use libfuzzer_sys::arbitrary::Unstructured;
use libfuzzer_sys::fuzz_target;
use mavlink::dialects::common::MavMessage;
use mavlink::{MavlinkVersion, Message};
use subt_mavlink::codec;
use subt_mavlink::Autopilot;
use subt_onboard::Onboard;

/// The messages `codec` reads: HEARTBEAT, SCALED_IMU, ATTITUDE, LOCAL_POSITION_NED,
/// COMMAND_LONG, OPTICAL_FLOW, HIGHRES_IMU, OPTICAL_FLOW_RAD, DISTANCE_SENSOR,
/// OBSTACLE_DISTANCE, ODOMETRY.
const IDS: [u32; 11] = [0, 26, 30, 32, 76, 100, 105, 106, 132, 330, 331];

fn handle(core: &mut Onboard, msg: &MavMessage, t_s: f64, yaw: f64) {
    match msg {
        MavMessage::HEARTBEAT(hb) => {
            let _ = codec::armed_and_offboard(hb, Autopilot::Px4);
            let _ = codec::armed_and_offboard(hb, Autopilot::Ardupilot);
        }
        MavMessage::COMMAND_LONG(c) => {
            if let Some(e) = codec::mission_event(c) {
                core.event(e);
            }
        }
        m => {
            let _ = codec::feed(core, m, t_s, yaw);
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let mut u = Unstructured::new(data);
    let Ok((settings, onboard)) = subt_fuzz::settings(&mut u) else {
        return;
    };
    let mut core = Onboard::new(&settings, &onboard).expect("default settings are valid");
    core.event(subt_onboard::MissionEvent::Engaged(true));
    let (mut t_s, mut steps) = (0.0, 0);
    if u.arbitrary::<bool>().unwrap_or(false) {
        // a raw frame stream
        let rest = u.take_rest();
        let mut reader = mavlink::MavlinkReader::new(rest);
        for _ in 0..256 {
            match reader.read_any_message::<MavMessage>() {
                Ok((_, msg)) => handle(&mut core, &msg, t_s, 0.3),
                Err(mavlink::error::MessageReadError::Io(_)) => break,
                Err(_) => continue,
            }
            t_s += 0.01;
            let out = core.step(t_s);
            subt_fuzz::check_step(&out, &settings, core.settings());
        }
        return;
    }
    while !u.is_empty() && steps < 64 {
        let Ok(pick) = u.arbitrary::<u8>() else { break };
        if pick & 0x80 != 0 {
            subt_fuzz::healthy(&mut core, t_s);
        }
        let id = match IDS.get(usize::from(pick & 0x7f) % 12) {
            Some(id) => *id,
            None => u.arbitrary::<u32>().unwrap_or(0) & 0x00ff_ffff,
        };
        let len = u.int_in_range(0usize..=255).unwrap_or(0);
        let Ok(payload) = u.bytes(len.min(u.len())) else {
            break;
        };
        let yaw = subt_fuzz::wild(&mut u, 0.3, 3.2).unwrap_or(f64::NAN);
        t_s += 0.01 * f64::from(u.int_in_range(0u8..=10).unwrap_or(5));
        for version in [MavlinkVersion::V2, MavlinkVersion::V1] {
            if let Ok(msg) = MavMessage::parse(version, id, payload) {
                handle(&mut core, &msg, t_s, yaw);
            }
        }
        if u.arbitrary::<bool>().unwrap_or(true) {
            let out = core.step(t_s);
            subt_fuzz::check_step(&out, &settings, core.settings());
            steps += 1;
        }
    }
});
