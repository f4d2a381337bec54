//! FMU state through the C API (FMI 2.0.4, section 2.1.8): restore and repeat gives bit-identical
//! results in the same and another instance; a master's rollback equals a fresh run; every way
//! to get the calls or the bytes wrong is fmi2Error with one log line and changes nothing.
mod common;

use common::*;
use fmi_sys::fmi2 as c;
use tracked_vehicle::ffi::*;
use tracked_vehicle::fmi::fmu_state::{checksum, HEADER_LEN};

/// Inputs that change over the run (so that the Jacobian reuse and step-size memory matter).
fn varying(k: usize) -> (f64, f64) {
    let k = k as f64;
    (8.0 + 2.0 * (0.05 * k).sin(), 5.0 + (0.11 * k).cos())
}

#[test]
fn restore_and_repeat_is_bit_identical_in_the_same_instance() {
    let mut a = Host::initialised();
    a.run(80, 0.01, varying);
    let saved = a.get_state();
    let t_saved = a.time;
    let first = a.run(120, 0.01, |k| varying(k + 80));
    // Change everything a state holds, then restore.
    assert_eq!(a.set("mu", 0.3), OK);
    a.run(7, 0.05, |_| (-3.0, 40.0));
    assert_eq!(a.set_state(saved), OK);
    assert_eq!(a.time, t_saved);
    assert_eq!(a.get("mu"), 0.9, "tunable parameter restored");
    let again = a.run(120, 0.01, |k| varying(k + 80));
    assert_eq!(first, again);
    // A state can be restored any number of times.
    assert_eq!(a.set_state(saved), OK);
    assert_eq!(a.run(120, 0.01, |k| varying(k + 80)), first);
    let mut s = saved;
    assert_eq!(a.free_state(&mut s), OK);
    assert!(s.is_null(), "fmi2FreeFMUstate sets *FMUstate to NULL");
    assert!(a.take().is_empty());
}

#[test]
fn serialized_state_continues_bit_identically_in_another_instance() {
    let mut a = Host::initialised();
    a.set("mu", 0.7);
    a.run(50, 0.02, varying);
    let s = a.get_state();
    let t_saved = a.time;
    let bytes = a.serialize(s);
    assert_eq!(&bytes[..8], b"RSFMI2ST");
    let expected = a.run(100, 0.02, |k| varying(k + 50));

    // A fresh instance, still in `instantiated`: the state brings it to stepComplete at t = 1.
    let mut b = Host::new();
    let sb = b.deserialize(&bytes);
    assert_eq!(b.set_state(sb), OK, "{:?}", b.take());
    assert_eq!(b.time, t_saved);
    assert_eq!(b.get("mu"), 0.7);
    assert_eq!(b.run(100, 0.02, |k| varying(k + 50)), expected);
    // Re-serializing the deserialized state gives the same bytes.
    assert_eq!(b.serialize(sb), bytes);
    assert!(a.take().is_empty() && b.take().is_empty());
}

#[test]
fn rollback_as_a_master_does_it_equals_a_fresh_run() {
    let history = |k: usize| varying(k);
    let input_a = |_k: usize| (12.0, 2.0);
    let input_b = |k: usize| (4.0 + 0.1 * k as f64, 9.0);

    let mut m = Host::initialised();
    m.run(60, 0.01, history);
    let saved = m.get_state();
    let with_a = m.run(30, 0.01, input_a);
    assert_eq!(m.set_state(saved), OK);
    let with_b = m.run(30, 0.01, input_b);
    assert_ne!(with_a, with_b);

    let mut fresh = Host::initialised();
    fresh.run(60, 0.01, history);
    assert_eq!(fresh.run(30, 0.01, input_b), with_b);
}

#[test]
fn get_fmu_state_overwrites_an_existing_state_in_place() {
    let mut a = Host::initialised();
    a.run(10, 0.01, turn);
    let mut s = a.get_state();
    let handle = s;
    a.run(10, 0.01, turn);
    let at_020 = a.all_reals();
    // SAFETY: `s` is a live state of `a`.
    assert_eq!(unsafe { fmi2GetFMUstate(a.c, &mut s) }, OK);
    assert_eq!(s, handle, "same handle, new content");
    a.run(10, 0.01, turn);
    assert_eq!(a.set_state(s), OK);
    assert_eq!(a.all_reals(), at_020);
    // Deserializing into an existing state overwrites it too.
    let bytes_010 = {
        let mut b = Host::initialised();
        b.run(10, 0.01, turn);
        let sb = b.get_state();
        b.serialize(sb)
    };
    assert_eq!(a.deserialize_into(&bytes_010, &mut s), OK);
    assert_eq!(s, handle);
    assert_eq!(a.set_state(s), OK);
    assert!((a.time - 0.1).abs() < 1e-15, "{}", a.time);
}

#[test]
fn states_follow_the_calling_sequence_and_restore_the_machine_state() {
    // Saved in `instantiated` with a parameter set: restoring goes back there.
    let mut a = Host::new();
    assert_eq!(a.set("mass", 9000.0), OK);
    let early = a.get_state();
    a.init(&[]);
    a.run(5, 0.01, turn);
    assert_eq!(a.set_state_only(early), OK);
    a.init(&[]); // setup and initialisation are allowed again
    assert_eq!(a.get("mass"), 9000.0);

    // After terminate, a restore makes the instance steppable again.
    let mut b = Host::initialised();
    b.run(5, 0.01, turn);
    let s = b.get_state();
    let next = b.run(3, 0.01, turn);
    // SAFETY: live instance.
    assert_eq!(unsafe { fmi2Terminate(b.c) }, OK);
    assert_eq!(b.step(0.01), ERROR);
    b.one_error(&["fmi2DoStep", "terminated"]);
    // `error` now: fmi2SetFMUstate is the standard's way back (FMI 2.0.4, section 2.1.3).
    assert_eq!(b.set_state(s), OK);
    assert_eq!(b.run(3, 0.01, turn), next);
}

// A discarded step rolled back with a state: tests/python/test_fmu_state.py (it needs the
// release build: the work bound that ends a 1e300 s step costs 40 times more in a debug build).

#[test]
fn bad_handles_and_pointers_are_errors_with_one_log_line() {
    let a = Host::initialised();
    let b = Host::initialised();
    let s = a.get_state();
    // SAFETY: every pointer passed is valid or NULL; bad handle *values* are the point.
    unsafe {
        assert_eq!(fmi2GetFMUstate(a.c, std::ptr::null_mut()), ERROR);
        a.one_error(&["fmi2GetFMUstate", "NULL"]);
        let mut bogus = 0x1234usize as c::fmi2FMUstate;
        assert_eq!(fmi2GetFMUstate(a.c, &mut bogus), ERROR);
        a.one_error(&["fmi2GetFMUstate", "*FMUstate is not a live FMU state"]);
        assert_eq!(fmi2SetFMUstate(a.c, bogus), ERROR);
        a.one_error(&["fmi2SetFMUstate", "FMUstate is not a live FMU state"]);
        assert_eq!(fmi2FreeFMUstate(a.c, &mut bogus), ERROR);
        a.one_error(&["fmi2FreeFMUstate", "*FMUstate is not a live FMU state"]);
        assert_eq!(fmi2SetFMUstate(a.c, std::ptr::null_mut()), ERROR);
        a.one_error(&["fmi2SetFMUstate", "FMUstate is NULL"]);
        assert_eq!(bogus, 0x1234usize as c::fmi2FMUstate, "left as it was");
        // Another instance's handle is refused, by each function.
        assert_eq!(fmi2SetFMUstate(b.c, s), ERROR);
        b.one_error(&["fmi2SetFMUstate", "another instance"]);
        let mut size = 0;
        assert_eq!(fmi2SerializedFMUstateSize(b.c, s, &mut size), ERROR);
        b.one_error(&["fmi2SerializedFMUstateSize", "FMUstate"]);
        assert_eq!(
            fmi2SerializedFMUstateSize(a.c, s, std::ptr::null_mut()),
            ERROR
        );
        a.one_error(&["fmi2SerializedFMUstateSize", "size is NULL"]);
    }
    // Buffer too small, NULL buffer.
    let a = Host::initialised();
    let s = a.get_state();
    let n = a.serialize(s).len();
    let mut small = vec![0u8; n - 1];
    // SAFETY: buffers of the sizes given.
    unsafe {
        assert_eq!(
            fmi2SerializeFMUstate(a.c, s, small.as_mut_ptr() as *mut c::fmi2Byte, n - 1),
            ERROR
        );
        a.one_error(&["fmi2SerializeFMUstate", "too small"]);
    }
    let a = Host::initialised();
    let s = a.get_state();
    // SAFETY: NULL buffer with size > 0 is what is tested.
    unsafe {
        assert_eq!(
            fmi2SerializeFMUstate(a.c, s, std::ptr::null_mut(), 10),
            ERROR
        );
        a.one_error(&["fmi2SerializeFMUstate", "NULL"]);
    }
    // An oversized buffer is zero-padded, and the padded bytes deserialize.
    let a = Host::initialised();
    let s = a.get_state();
    let mut big = vec![0xaau8; n + 16];
    // SAFETY: buffer of the size given.
    unsafe {
        assert_eq!(
            fmi2SerializeFMUstate(a.c, s, big.as_mut_ptr() as *mut c::fmi2Byte, n + 16),
            OK
        );
    }
    assert!(big[n..].iter().all(|&b| b == 0));
    let s2 = a.deserialize(&big);
    let mut s2 = s2;
    assert_eq!(a.free_state(&mut s2), OK);
    // Freeing NULL is fine; a stale copy of a freed handle is refused.
    let mut s3 = a.get_state();
    let stale = s3;
    assert_eq!(a.free_state(&mut s3), OK);
    assert_eq!(
        a.free_state(&mut s3),
        OK,
        "*FMUstate is NULL now: nothing to do"
    );
    let mut stale_copy = stale;
    assert_eq!(a.free_state(&mut stale_copy), ERROR);
    a.one_error(&["fmi2FreeFMUstate"]);
    // fmi2FreeInstance frees the states the host still holds (valgrind checks the C host).
}

/// Every corruption of the bytes is one error line; the instance's values and the target state
/// are unchanged, and a good state brings the instance back.
#[test]
fn corrupt_truncated_and_foreign_bytes_are_refused_and_change_nothing() {
    let mut a = Host::initialised();
    a.run(30, 0.01, turn);
    let good = a.get_state();
    let bytes = a.serialize(good);
    let before = a.all_reals();
    let next = {
        let mut probe = Host::new();
        let s = probe.deserialize(&bytes);
        probe.set_state(s);
        probe.run(5, 0.01, turn)
    };

    let recompute = |mut b: Vec<u8>| {
        let sum = checksum(&b[HEADER_LEN..]);
        b[20..28].copy_from_slice(&sum.to_le_bytes());
        b
    };
    let mut cases: Vec<(String, Vec<u8>, &str)> = vec![
        ("empty".into(), vec![], "too short"),
        (
            "foreign".into(),
            b"PK\x03\x04 a zip file, not a state at all....".to_vec(),
            "magic",
        ),
        (
            "trailing garbage".into(),
            [&bytes[..], b"x"].concat(),
            "not zero",
        ),
    ];
    let mut v = bytes.clone();
    v[8] = 2;
    cases.push(("format version 2".into(), v, "version 2"));
    let mut v = bytes.clone();
    v[12..20].copy_from_slice(&(1u64 << 40).to_le_bytes());
    cases.push(("length field".into(), v, "truncated"));
    // Another build's GUID (same length, valid checksum).
    let at = HEADER_LEN
        + bytes[HEADER_LEN..]
            .iter()
            .position(|&b| b == b'{')
            .expect("GUID in the body");
    let mut v = bytes.clone();
    v[at + 1] = if v[at + 1] == b'0' { b'1' } else { b'0' };
    cases.push(("other GUID".into(), recompute(v), "GUID"));
    for n in [1, 7, 8, 20, 27, 28, 29, bytes.len() / 2, bytes.len() - 1] {
        cases.push((format!("truncated to {n}"), bytes[..n].to_vec(), ""));
    }
    // Every single-bit flip of the body is caught by the checksum.
    for i in (HEADER_LEN..bytes.len()).step_by(3) {
        let mut v = bytes.clone();
        v[i] ^= 1 << (i % 8);
        cases.push((format!("bit flip at {i}"), v, "corrupt"));
    }
    // A body that decodes but holds nonsense (checksum fixed up): X = NaN.
    let x = a.get("X").to_le_bytes();
    let x_at = bytes
        .windows(8)
        .position(|w| w == x)
        .expect("X in the body");
    let mut v = bytes.clone();
    v[x_at..x_at + 8].copy_from_slice(&f64::NAN.to_le_bytes());
    cases.push(("crafted NaN".into(), recompute(v), "not finite"));

    for (what, bad, detail) in &cases {
        let mut target = a.get_state();
        let handle = target;
        assert_eq!(a.deserialize_into(bad, &mut target), ERROR, "{what}");
        a.one_error(&["fmi2DeSerializeFMUstate", detail]);
        assert_eq!(target, handle, "{what}: handle unchanged");
        let mut fresh: c::fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(a.deserialize_into(bad, &mut fresh), ERROR, "{what}");
        a.take();
        assert!(fresh.is_null(), "{what}: no state made");
        // Values unchanged (fmi2GetReal is allowed in `error`) and the target still the good one.
        assert_eq!(a.all_reals(), before, "{what}");
        assert_eq!(a.serialize(target), bytes, "{what}");
        assert_eq!(
            a.set_state(good),
            OK,
            "{what}: a good state recovers the instance"
        );
        assert_eq!(a.free_state(&mut target), OK);
    }
    assert_eq!(a.run(5, 0.01, turn), next);
}

#[test]
fn states_survive_reset_and_states_of_reset_instances_restore() {
    let mut a = Host::initialised();
    a.run(10, 0.01, turn);
    let s = a.get_state();
    let next = a.run(4, 0.01, turn);
    // SAFETY: live instance.
    assert_eq!(unsafe { fmi2Reset(a.c) }, OK);
    assert_eq!(a.set_state(s), OK);
    assert_eq!(a.run(4, 0.01, turn), next);
}
