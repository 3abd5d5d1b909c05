//! The handshake check and its message.

use hil_protocol::{
    ErrorCode, LAYOUT, Mismatch, PROTOCOL_VERSION, SCHEMA, Version, check_hello, check_hello_ack,
    fnv1a,
};

#[test]
fn matching_versions_pass() {
    assert_eq!(check_hello(PROTOCOL_VERSION, SCHEMA), Ok(()));
    assert_eq!(check_hello_ack(PROTOCOL_VERSION, SCHEMA), Ok(()));
}

#[test]
fn a_protocol_mismatch_names_both_sides() {
    // The core (this build) receives a Hello from a host that speaks the next protocol.
    let next = PROTOCOL_VERSION + 1;
    let err = check_hello(next, 0x1234).unwrap_err();
    assert_eq!(
        err.to_string(),
        format!(
            "host speaks protocol {next} (schema 0x0000000000001234), core speaks protocol \
             {PROTOCOL_VERSION} (schema {SCHEMA:#018x})"
        )
    );
    assert_eq!(err.error_code(), ErrorCode::VersionMismatch);
}

#[test]
fn the_issue_example_text() {
    let m = Mismatch {
        host: Version {
            protocol: 1,
            schema: 0xAB,
        },
        core: Version {
            protocol: 2,
            schema: 0xCD,
        },
    };
    assert_eq!(
        m.to_string(),
        "host speaks protocol 1 (schema 0x00000000000000ab), core speaks protocol 2 (schema \
         0x00000000000000cd)"
    );
}

#[test]
fn the_host_side_check_puts_the_core_second() {
    let err = check_hello_ack(PROTOCOL_VERSION + 1, SCHEMA).unwrap_err();
    assert_eq!(err.host, Version::OURS);
    assert_eq!(err.core.protocol, PROTOCOL_VERSION + 1);
    assert!(
        err.to_string()
            .starts_with(&format!("host speaks protocol {PROTOCOL_VERSION} ("))
    );
}

#[test]
fn a_schema_only_mismatch_is_a_schema_error() {
    let err = check_hello(PROTOCOL_VERSION, SCHEMA ^ 1).unwrap_err();
    assert_eq!(err.error_code(), ErrorCode::SchemaMismatch);
}

#[test]
fn schema_is_fnv1a_of_the_layout_and_the_capacities() {
    // FNV-1a test vectors.
    assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
    assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
    assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
    assert_ne!(SCHEMA, fnv1a(LAYOUT.as_bytes()), "capacities are mixed in");
    assert_ne!(SCHEMA, 0);
    for name in [
        "HostMsg",
        "CoreMsg",
        "SensorFrame",
        "Telemetry",
        "MotorCommand",
        "TargetReport",
        "Preset",
        "QueryKind",
        "ErrorCode",
    ] {
        assert!(LAYOUT.contains(&format!("\n{name} = ")) || LAYOUT.starts_with(name));
    }
}
