//! The `.prt` file: round trip, and one clear error for every way it can be wrong.

use super::*;
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("whiteout-prt-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn plane() -> PrtMesh {
    PrtMesh::from_mesh_data(&crate::mesh::plane(1.0)).unwrap()
}

fn quiet(order: usize) -> BakeSettings {
    BakeSettings { order, samples: 16, quiet: true, ..Default::default() }
}

fn small_file() -> Vec<u8> {
    encode(&bake(&plane(), &quiet(2)).unwrap())
}

/// The files in `dir` other than `keep`.
fn others(dir: &Path, keep: &[&str]) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !keep.contains(&n.as_str()))
        .collect()
}

#[test]
fn prt_file_round_trips_and_is_written_atomically() {
    let dir = scratch("roundtrip");
    let mesh = plane();
    let baked = bake(&mesh, &quiet(4)).unwrap();
    let path = dir.join("plane.prt");
    write_prt(&path, &baked).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[..4], b"WPRT");
    assert_eq!(bytes.len() as u64, file_len(4, 4).unwrap());
    assert_eq!(bytes.len(), HEADER_BYTES + 4 * 4 * (16 + 4) + 4);
    assert_eq!(read_prt_for(&path, &mesh).unwrap(), baked);
    assert_eq!(others(&dir, &["plane.prt"]), Vec::<String>::new(), "a temporary file was left behind");
    // Overwriting replaces the old file.
    let again = bake(&mesh, &BakeSettings { seed: 1, ..quiet(4) }).unwrap();
    write_prt(&path, &again).unwrap();
    assert_eq!(read_prt(&path).unwrap(), again);
}

#[test]
fn every_flipped_byte_is_caught_with_the_error_for_its_field() {
    let good = small_file();
    assert!(decode(&good).is_ok());
    for at in 0..good.len() {
        let mut b = good.clone();
        b[at] ^= 0xff; // an 8-bit burst: CRC32 catches every burst up to 32 bits
        let e = decode(&b).expect_err(&format!("byte {at} flipped and still accepted"));
        let ok = match at {
            0..=3 => matches!(e, FileError::NotPrt { .. }),
            4..=7 => matches!(e, FileError::UnsupportedVersion { .. }),
            // order and vertex count decide the length: a wrong one reads as short or corrupt
            8..=15 => matches!(e, FileError::Checksum { .. } | FileError::Truncated { .. }),
            _ => matches!(e, FileError::Checksum { .. }),
        };
        assert!(ok, "byte {at}: {e}");
    }
}

#[test]
fn every_truncation_is_reported_with_expected_and_found_sizes() {
    let good = small_file();
    for len in 1..good.len() {
        match decode(&good[..len]) {
            Err(FileError::Truncated { expected, found, at_least }) => {
                assert_eq!(found, len as u64);
                assert!(expected > found);
                assert!(at_least || expected == good.len() as u64, "length {len}: expected {expected}");
            }
            other => panic!("length {len}: {other:?}"),
        }
    }
    let msg = decode(&good[..100]).unwrap_err().to_string();
    assert_eq!(msg, format!("truncated: expected {} bytes, found 100", good.len()));
}

#[test]
fn not_a_prt_file_and_unknown_versions_are_named() {
    for junk in [&b""[..], b"\x89PNG\r\n\x1a\n0000", b"glTF\x02\x00\x00\x00", b"W"] {
        let e = decode(junk).unwrap_err();
        assert!(matches!(e, FileError::NotPrt { .. }) || (junk == b"W" && matches!(e, FileError::Truncated { .. })), "{junk:?}: {e}");
    }
    assert_eq!(decode(b"\x89PNG").unwrap_err().to_string(), "not a PRT file (expected the magic bytes \"WPRT\", found 89 50 4e 47)");
    let mut b = small_file();
    b[4..8].copy_from_slice(&1u32.to_le_bytes());
    let e = decode(&b).unwrap_err();
    assert_eq!(e, FileError::UnsupportedVersion { found: 1, supported: 2 });
    assert!(e.to_string().starts_with("PRT format version 1 is not supported (this build reads version 2)"));
}

/// Rewrites the checksum so that only the edit under test is wrong.
fn reseal(b: &mut [u8]) {
    let n = b.len() - 4;
    let crc = crc32fast::hash(&b[..n]);
    b[n..].copy_from_slice(&crc.to_le_bytes());
}

#[test]
fn intact_files_with_impossible_headers_or_trailing_bytes_are_invalid() {
    let good = small_file();
    let mut order = good.clone();
    order[8..12].copy_from_slice(&7u32.to_le_bytes());
    reseal(&mut order);
    assert!(matches!(decode(&order), Err(FileError::Invalid(m)) if m.contains("order 7")));
    let mut nan = good.clone();
    nan[HEADER_BYTES..HEADER_BYTES + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    reseal(&mut nan);
    assert!(matches!(decode(&nan), Err(FileError::Invalid(m)) if m.contains("not finite")));
    let mut long = good.clone();
    long.extend_from_slice(b"tail");
    assert!(matches!(decode(&long), Err(FileError::Invalid(m)) if m.contains("4 bytes after the checksum")));
    let mut sealed_long = long.clone();
    reseal(&mut sealed_long);
    assert!(matches!(decode(&sealed_long), Err(FileError::Invalid(m)) if m.contains("promises")));
}

#[test]
fn a_file_baked_for_another_mesh_is_stale_with_both_hashes() {
    let dir = scratch("stale");
    let path = dir.join("m.prt");
    let mesh = plane();
    write_prt(&path, &bake(&mesh, &quiet(2)).unwrap()).unwrap();
    let mut moved = mesh.clone();
    moved.positions[0][1] += 0.5;
    let e = read_prt_for(&path, &moved).unwrap_err();
    assert_eq!(e.file_error(), Some(&FileError::Stale { file: mesh.hash(), mesh: moved.hash() }));
    assert_eq!(
        e.to_string(),
        format!("{}: stale: baked for mesh hash {:016x}, this mesh hashes to {:016x}; re-run whiteout bake-prt", path.display(), mesh.hash(), moved.hash())
    );
}

#[test]
fn load_or_bake_reuses_a_good_file_and_rebakes_a_missing_stale_corrupt_or_different_one() {
    let dir = scratch("cache");
    let path = dir.join("plane.prt");
    let mesh = plane();
    let s = quiet(3);
    let (first, why) = load_or_bake(&path, &mesh, &s).unwrap();
    assert!(matches!(&why, PrtSource::Baked { reason } if reason.contains("cannot open")), "{why:?}");
    let (again, src) = load_or_bake(&path, &mesh, &s).unwrap();
    assert_eq!((again, src), (first.clone(), PrtSource::Loaded));

    let mut bytes = std::fs::read(&path).unwrap();
    bytes[HEADER_BYTES + 1] ^= 0x10;
    std::fs::write(&path, &bytes).unwrap();
    let (fixed, why) = load_or_bake(&path, &mesh, &s).unwrap();
    assert!(matches!(&why, PrtSource::Baked { reason } if reason.contains("checksum mismatch")), "{why:?}");
    assert_eq!(fixed, first);

    // A bake by another baker version is stale, whatever its settings.
    let mut other_baker = std::fs::read(&path).unwrap();
    other_baker[44..48].copy_from_slice(&(BAKER_VERSION + 1).to_le_bytes());
    reseal(&mut other_baker);
    std::fs::write(&path, &other_baker).unwrap();
    let (rebaked, why) = load_or_bake(&path, &mesh, &s).unwrap();
    let want = format!("baked by baker version {}; this build's baker is version {BAKER_VERSION}", BAKER_VERSION + 1);
    assert!(matches!(&why, PrtSource::Baked { reason } if *reason == want), "{why:?}");
    assert_eq!((rebaked, load_or_bake(&path, &mesh, &s).unwrap().1), (first.clone(), PrtSource::Loaded));

    let (_, why) = load_or_bake(&path, &mesh, &BakeSettings { samples: 8, ..s.clone() }).unwrap();
    assert!(matches!(&why, PrtSource::Baked { reason } if reason.contains("8 samples")), "{why:?}");

    let mut moved = mesh.clone();
    moved.positions[1][0] += 0.25;
    let (rebaked, why) = load_or_bake(&path, &moved, &s).unwrap();
    assert!(matches!(&why, PrtSource::Baked { reason } if reason.contains("stale")), "{why:?}");
    assert_eq!(rebaked.header.mesh_hash, moved.hash());
    assert_eq!(read_prt_for(&path, &moved).unwrap(), rebaked, "the new bake was written");
}

#[test]
fn writing_into_a_missing_directory_fails_cleanly_and_leaves_nothing() {
    let dir = scratch("nowrite");
    let baked = bake(&plane(), &quiet(2)).unwrap();
    let e = write_prt(&dir.join("no/such/dir/x.prt"), &baked).unwrap_err();
    assert!(matches!(e.file_error(), Some(FileError::Write(_))), "{e}");
    assert!(e.to_string().contains("no/such/dir/x.prt: cannot write:"), "{e}");
    let e = write_prt(&dir, &baked).unwrap_err();
    assert!(e.to_string().contains("cannot write: is a directory (expected a file name)"), "{e}");
    assert_eq!(others(&dir, &[]), Vec::<String>::new());
}

#[test]
fn a_missing_file_is_an_open_error_naming_it() {
    let e = read_prt(Path::new("/nonexistent/whiteout/x.prt")).unwrap_err();
    assert_eq!(e.to_string(), "/nonexistent/whiteout/x.prt: cannot open: No such file or directory");
}
