//! Tripwires for `LAYOUT`: these stop compiling or fail when a message type, or a brain-core
//! type a message carries, changes its fields or variants. Whoever fixes them must update
//! `LAYOUT` in `src/handshake.rs`, bump `PROTOCOL_VERSION` and re-bless the golden vectors.

use brain_core::brain::MAX_BEHAVIORS;
use brain_core::eb::EB_TARGETS;
use brain_core::fb::FB_VALUES;
use brain_core::io::{FEATURES, MAX_DETECTIONS, ODORS, SONARS};
use brain_core::{
    Behavior, Detection, Level, MotorCommand, Odometry, Reaction, Reason, SensorFrame,
    TargetReport, Telemetry, VisualFeatures,
};
use heapless::Vec;
use hil_protocol::{CoreMsg, ErrorCode, HostMsg, LAYOUT, Preset, QueryKind, StopReason};

/// Binds every field with its type: a new, removed, renamed or retyped field breaks this.
#[allow(unused_variables, clippy::too_many_arguments)]
fn fields(f: SensorFrame, t: Telemetry, c: MotorCommand) {
    let SensorFrame {
        seq,
        odometry,
        odor,
        punishment,
        reward,
        battery,
        detections,
        sonar_mm,
        contact,
    } = f;
    let _: (u32, [Level; ODORS], Level, Level, Level, u8) =
        (seq, odor, punishment, reward, battery, contact);
    let _: [u16; SONARS] = sonar_mm;
    let _: Vec<Detection, MAX_DETECTIONS> = detections.clone();
    let Odometry {
        x_mm,
        y_mm,
        heading,
    } = odometry;
    let _: (i32, i32, u16) = (x_mm, y_mm, heading);
    let Level(level) = punishment;
    let _: u16 = level;
    for d in detections {
        let Detection {
            distance_mm,
            bearing,
            features,
        } = d;
        let _: (u16, i16) = (distance_mm, bearing);
        let VisualFeatures {
            hue_deg,
            orientation_deg,
            size_cm2,
            cog_height_mm,
            wideness_mm,
            height_mm,
        } = features;
        let _: [u16; 6] = [
            hue_deg,
            orientation_deg,
            size_cm2,
            cog_height_mm,
            wideness_mm,
            height_mm,
        ];
    }
    let MotorCommand {
        turn,
        forward_mm,
        speed_mm_s,
        behavior,
        reason,
    } = c;
    let _: (i16, i16, u16, Behavior, Reason) = (turn, forward_mm, speed_mm_s, behavior, reason);
    let Telemetry {
        seq,
        robot_step,
        mb_spikes,
        mb_reaction,
        mb_weights,
        bsn_spikes,
        selected,
        drives,
        fb_values,
        fb_danger,
        eb_r_mm,
        eb_nu,
        targets,
        digest,
    } = t;
    let _: (u32, u32, [u16; 6], Reaction, [[i32; 2]; ODORS]) =
        (seq, robot_step, mb_spikes, mb_reaction, mb_weights);
    let _: (Vec<u16, MAX_BEHAVIORS>, Option<u8>, Vec<i32, MAX_BEHAVIORS>) =
        (bsn_spikes, selected, drives);
    let _: [Vec<(i32, i32), FB_VALUES>; FEATURES] = fb_values;
    let _: (i32, i32, u32, u64) = (fb_danger, eb_r_mm, eb_nu, digest);
    let _: Vec<TargetReport, EB_TARGETS> = targets.clone();
    for r in targets {
        let TargetReport {
            template,
            x_mm,
            y_mm,
        } = r;
        let _: (u8, i32, i32) = (template, x_mm, y_mm);
    }
}

#[test]
fn the_field_tripwire_compiles() {
    fields(
        SensorFrame::default(),
        Telemetry::default(),
        MotorCommand::default(),
    );
}

fn index<T: serde::Serialize>(x: &T) -> u8 {
    let mut buf = [0u8; 1024];
    postcard::to_slice(x, &mut buf).unwrap()[0]
}

/// The wire index of every variant, by exhaustive match: a new variant breaks the match, a
/// reordered one fails the test.
#[test]
fn enum_variant_indices_are_as_in_the_layout() {
    use Behavior as B;
    for b in [
        B::InitialEscape,
        B::Explore,
        B::Approach,
        B::Escape,
        B::Homing,
        B::AvoidObstacle,
        B::Rest,
    ] {
        let i = match b {
            B::InitialEscape => 0,
            B::Explore => 1,
            B::Approach => 2,
            B::Escape => 3,
            B::Homing => 4,
            B::AvoidObstacle => 5,
            B::Rest => 6,
        };
        assert_eq!(index(&b), i, "{b:?}");
    }
    use Reason as R;
    for r in [
        R::Startup,
        R::Bsn,
        R::Mb,
        R::Fb,
        R::Pb,
        R::Eb,
        R::Sonar,
        R::Contact,
    ] {
        let i = match r {
            R::Startup => 0,
            R::Bsn => 1,
            R::Mb => 2,
            R::Fb => 3,
            R::Pb => 4,
            R::Eb => 5,
            R::Sonar => 6,
            R::Contact => 7,
        };
        assert_eq!(index(&r), i, "{r:?}");
    }
    for r in [Reaction::None, Reaction::Escape, Reaction::Approach] {
        let i = match r {
            Reaction::None => 0,
            Reaction::Escape => 1,
            Reaction::Approach => 2,
        };
        assert_eq!(index(&r), i, "{r:?}");
    }
    for (i, p) in Preset::ALL.iter().enumerate() {
        let j = match p {
            Preset::Olfactory => 0,
            Preset::Visual => 1,
            Preset::Ellipsoid => 2,
            Preset::Rescue => 3,
            Preset::BsnTest => 4,
        };
        assert_eq!((index(p), i), (j, j as usize), "{p:?}");
    }
    for q in [QueryKind::Targets, QueryKind::Digest] {
        let i = match q {
            QueryKind::Targets => 0,
            QueryKind::Digest => 1,
        };
        assert_eq!(index(&q), i, "{q:?}");
    }
    use ErrorCode as E;
    for e in [
        E::VersionMismatch,
        E::SchemaMismatch,
        E::NotConfigured,
        E::BadFrame,
        E::Unsupported,
    ] {
        let i = match e {
            E::VersionMismatch => 0,
            E::SchemaMismatch => 1,
            E::NotConfigured => 2,
            E::BadFrame => 3,
            E::Unsupported => 4,
        };
        assert_eq!(index(&e), i, "{e:?}");
    }
    for r in [StopReason::SensorTimeout, StopReason::Panic] {
        let i = match r {
            StopReason::SensorTimeout => 0,
            StopReason::Panic => 1,
        };
        assert_eq!(index(&r), i, "{r:?}");
    }
}

#[test]
fn message_variant_indices_are_as_in_the_layout() {
    let host = [
        HostMsg::Hello {
            protocol: 0,
            schema: 0,
        },
        HostMsg::Configure {
            preset: Preset::Visual,
            seed: 0,
        },
        HostMsg::Sensors(SensorFrame::default()),
        HostMsg::Query(QueryKind::Targets),
        HostMsg::Reset,
    ];
    for m in &host {
        let i = match m {
            HostMsg::Hello { .. } => 0,
            HostMsg::Configure { .. } => 1,
            HostMsg::Sensors(_) => 2,
            HostMsg::Query(_) => 3,
            HostMsg::Reset => 4,
        };
        assert_eq!(index(m), i, "{m:?}");
    }
    let core = [
        CoreMsg::HelloAck {
            protocol: 0,
            schema: 0,
            build_id: 0,
            max_frame: 0,
            max_detections: 0,
            failsafe_ms: 0,
        },
        CoreMsg::Command(MotorCommand::default(), Telemetry::default()),
        CoreMsg::Report(Vec::new()),
        CoreMsg::Digest(0),
        CoreMsg::Error(ErrorCode::BadFrame),
        CoreMsg::Stop(StopReason::Panic),
    ];
    for m in &core {
        let i = match m {
            CoreMsg::HelloAck { .. } => 0,
            CoreMsg::Command(..) => 1,
            CoreMsg::Report(_) => 2,
            CoreMsg::Digest(_) => 3,
            CoreMsg::Error(_) => 4,
            CoreMsg::Stop(_) => 5,
        };
        assert_eq!(index(m), i, "{m:?}");
    }
}

#[test]
fn the_layout_lists_variants_in_wire_order() {
    for (ty, variants) in [
        (
            "Behavior",
            "InitialEscape, Explore, Approach, Escape, Homing, AvoidObstacle, Rest",
        ),
        ("Reason", "Startup, Bsn, Mb, Fb, Pb, Eb, Sonar, Contact"),
        ("Reaction", "None, Escape, Approach"),
        ("Preset", "Olfactory, Visual, Ellipsoid, Rescue, BsnTest"),
        ("QueryKind", "Targets, Digest"),
        (
            "ErrorCode",
            "VersionMismatch, SchemaMismatch, NotConfigured, BadFrame, Unsupported",
        ),
        ("StopReason", "SensorTimeout, Panic"),
    ] {
        let line = format!("{ty} = enum {{ {variants} }}");
        assert!(LAYOUT.contains(&line), "LAYOUT lacks `{line}`");
    }
}
