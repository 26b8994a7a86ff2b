use std::collections::BTreeMap;
use std::fs::OpenOptions;
use std::io::{Seek, SeekFrom, Write};
use std::sync::Arc;
use std::time::{Duration, SystemTime};

use filetime::FileTime;
use relievo_value::{ContentHash, hash_bytes};

use super::*;

fn store() -> (tempfile::TempDir, Store) {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(dir.path().join("cache")).unwrap();
    (dir, store)
}

fn record(outputs: &[(&str, ContentHash)]) -> KeyRecord {
    KeyRecord {
        kind: "test.node".into(),
        node_version: 1,
        outputs: outputs
            .iter()
            .map(|(port, hash)| {
                (
                    (*port).to_string(),
                    OutputRef {
                        type_name: "Bytes".into(),
                        type_version: 1,
                        hash: *hash,
                    },
                )
            })
            .collect::<BTreeMap<_, _>>(),
        files: vec![],
        folders: vec![],
        wall_ms: 1.25,
    }
}

fn key(name: &str) -> ContentHash {
    hash_bytes(format!("key:{name}").as_bytes())
}

fn ago(secs: u64) -> FileTime {
    FileTime::from_system_time(SystemTime::now() - Duration::from_secs(secs))
}

/// Every file (not directory) under `dir`, recursively.
fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(files_under(&p));
        } else {
            out.push(p);
        }
    }
    out
}

fn write_temp_file(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    fs::create_dir_all(dir).unwrap();
    let p = dir.join(name);
    fs::write(&p, bytes).unwrap();
    p
}

#[test]
fn open_creates_layout() {
    let (_d, s) = store();
    assert!(s.root().join("objects").is_dir());
    assert!(s.root().join("keys").is_dir());
}

#[test]
fn object_round_trip() {
    let (_d, s) = store();
    let h = s.put_object(b"hello relievo").unwrap();
    assert!(s.has_object(&h));
    assert_eq!(
        s.get_object(&h).unwrap().as_deref(),
        Some(&b"hello relievo"[..])
    );
    assert_eq!(s.corrupt_discarded(), 0);
}

#[test]
fn object_name_is_blake3_of_bytes() {
    let (_d, s) = store();
    let h = s.put_object(b"abc").unwrap();
    assert_eq!(
        h.to_hex(),
        "6437b3ac38465133ffb63b75273a8db548c558465d79db03fd359c6cd5bd9d85"
    );
    let expected = s
        .root()
        .join("objects/64/37b3ac38465133ffb63b75273a8db548c558465d79db03fd359c6cd5bd9d85");
    assert_eq!(s.object_path(&h), expected);
    assert!(expected.is_file());
}

#[test]
fn put_twice_is_idempotent() {
    let (_d, s) = store();
    let a = s.put_object(b"same").unwrap();
    let b = s.put_object(b"same").unwrap();
    s.put_object_hashed(&a, b"same").unwrap();
    assert_eq!(a, b);
    let st = s.stats().unwrap();
    assert_eq!((st.objects, st.object_bytes, st.temp_files), (1, 4, 0));
}

#[test]
fn missing_object_and_key_are_misses() {
    let (_d, s) = store();
    let h = hash_bytes(b"never stored");
    assert!(!s.has_object(&h));
    assert_eq!(s.get_object(&h).unwrap(), None);
    assert_eq!(s.get_key(&h).unwrap(), None);
    s.remove_key(&h).unwrap();
    assert_eq!(s.corrupt_discarded(), 0);
}

#[test]
fn overwritten_object_is_discarded_then_reput() {
    let (_d, s) = store();
    let bytes = vec![7u8; 4096];
    let h = s.put_object(&bytes).unwrap();
    let path = s.object_path(&h);
    let mut f = OpenOptions::new().write(true).open(&path).unwrap();
    f.seek(SeekFrom::Start(100)).unwrap();
    f.write_all(b"bit rot").unwrap();
    drop(f);

    assert_eq!(s.get_object(&h).unwrap(), None);
    assert_eq!(s.corrupt_discarded(), 1);
    assert!(!path.exists());

    assert_eq!(s.put_object(&bytes).unwrap(), h);
    assert_eq!(s.get_object(&h).unwrap(), Some(bytes));
    assert_eq!(s.corrupt_discarded(), 1);
}

#[test]
fn truncated_object_is_discarded() {
    let (_d, s) = store();
    let h = s.put_object(&[1u8; 1000]).unwrap();
    let path = s.object_path(&h);
    OpenOptions::new()
        .write(true)
        .open(&path)
        .unwrap()
        .set_len(500)
        .unwrap();
    assert_eq!(s.get_object(&h).unwrap(), None);
    assert_eq!(s.corrupt_discarded(), 1);
    assert!(!s.has_object(&h));
}

#[test]
fn key_round_trip_and_remove() {
    let (_d, s) = store();
    let h = s.put_object(b"out").unwrap();
    let mut rec = record(&[("out", h)]);
    rec.files.push(FileRef {
        path: "out/x.png".into(),
        hash: hash_bytes(b"png"),
    });
    let k = key("a");
    s.put_key(&k, &rec).unwrap();
    assert_eq!(s.get_key(&k).unwrap(), Some(rec.clone()));
    let text = fs::read_to_string(s.key_path(&k)).unwrap();
    assert!(text.contains(&h.to_hex()) && text.contains('\n'), "{text}");

    rec.wall_ms = 99.0;
    s.put_key(&k, &rec).unwrap();
    assert_eq!(s.get_key(&k).unwrap().unwrap().wall_ms, 99.0);

    s.remove_key(&k).unwrap();
    assert_eq!(s.get_key(&k).unwrap(), None);
}

#[test]
fn unparseable_key_is_discarded() {
    let (_d, s) = store();
    let k = key("broken");
    s.put_key(&k, &record(&[])).unwrap();
    let path = s.key_path(&k);
    fs::write(&path, b"{\"kind\": \"test.node\", \"node_ver").unwrap();
    assert_eq!(s.get_key(&k).unwrap(), None);
    assert_eq!(s.corrupt_discarded(), 1);
    assert!(!path.exists());
}

#[test]
fn temp_files_are_ignored_by_reads_and_counted_by_stats() {
    let (_d, s) = store();
    let h = hash_bytes(b"content");
    let shard = s.object_path(&h).parent().unwrap().to_path_buf();
    write_temp_file(&shard, ".tmp-1-0-0", b"cont");
    write_temp_file(&s.root().join("keys/ab"), ".tmp-2-0-0", b"{");
    assert!(!s.has_object(&h));
    assert_eq!(s.get_object(&h).unwrap(), None);
    let st = s.stats().unwrap();
    assert_eq!((st.objects, st.keys), (0, 0));
    assert_eq!((st.temp_files, st.temp_bytes), (2, 5));
    assert_eq!(st.oldest_use, None);
}

#[test]
fn gc_removes_only_old_temp_files() {
    let (_d, s) = store();
    let shard = s.root().join("objects/00");
    // Both written by a running process (this one): only age tells the abandoned one.
    let me = std::process::id();
    let old = write_temp_file(&shard, &format!(".tmp-{me}-0-0"), b"abandoned");
    let fresh = write_temp_file(&shard, &format!(".tmp-{me}-1-0"), b"in flight");
    filetime::set_file_mtime(&old, ago(3600)).unwrap();

    let r = s.gc(u64::MAX).unwrap();
    assert_eq!(r.removed_temp, 1);
    assert_eq!(r.freed_bytes, 9);
    assert!(!old.exists());
    assert!(fresh.exists());
    assert_eq!(s.stats().unwrap().temp_files, 1);
}

#[test]
fn stats_count_objects_and_keys() {
    let (_d, s) = store();
    let a = s.put_object(&[1u8; 100]).unwrap();
    let b = s.put_object(&[2u8; 200]).unwrap();
    s.put_key(&key("a"), &record(&[("x", a), ("y", b)]))
        .unwrap();
    let st = s.stats().unwrap();
    assert_eq!((st.objects, st.object_bytes), (2, 300));
    assert_eq!(st.keys, 1);
    let key_len = fs::metadata(s.key_path(&key("a"))).unwrap().len();
    assert_eq!(st.key_bytes, key_len);
    assert_eq!(st.total_bytes(), 300 + key_len);
    assert!(st.oldest_use.is_some() && st.oldest_use <= st.newest_use);
    let text = st.to_string();
    assert!(text.contains("objects:     2 (300 B)"), "{text}");
    assert!(text.contains("last used:"), "{text}");
}

#[test]
fn stats_ignore_foreign_files() {
    let (_d, s) = store();
    fs::write(s.root().join("objects/README"), b"hi").unwrap();
    write_temp_file(&s.root().join("objects/zz"), "not-a-hash", b"x");
    write_temp_file(&s.root().join("objects/AB"), &"C".repeat(62), b"x");
    let st = s.stats().unwrap();
    assert_eq!(st, Stats::default());
}

#[test]
fn gc_evicts_least_recently_used_first() {
    let (_d, s) = store();
    let size = 1000;
    let a = s.put_object(&vec![b'a'; size]).unwrap();
    let b = s.put_object(&vec![b'b'; size]).unwrap();
    let c = s.put_object(&vec![b'c'; size]).unwrap();
    let (rec_a, rec_b, rec_c) = (
        record(&[("out", a)]),
        record(&[("out", b)]),
        record(&[("out", c)]),
    );
    s.put_key(&key("a"), &rec_a).unwrap();
    s.put_key(&key("b"), &rec_b).unwrap();
    s.put_key(&key("c"), &rec_c).unwrap();
    filetime::set_file_mtime(s.object_path(&a), ago(300)).unwrap();
    filetime::set_file_mtime(s.object_path(&b), ago(200)).unwrap();
    filetime::set_file_mtime(s.object_path(&c), ago(100)).unwrap();
    // `a` is the oldest, but is used now.
    s.touch(&key("a"), &rec_a).unwrap();

    let before = s.stats().unwrap();
    let fits_two = before.key_bytes + 2 * size as u64;
    let r = s.gc(fits_two).unwrap();

    assert!(s.has_object(&a), "the touched object stays");
    assert!(!s.has_object(&b), "the least recently used object goes");
    assert!(s.has_object(&c));
    assert_eq!(s.get_key(&key("b")).unwrap(), None);
    assert_eq!(s.get_key(&key("a")).unwrap(), Some(rec_a));
    assert_eq!(s.get_key(&key("c")).unwrap(), Some(rec_c));
    assert_eq!(
        (r.removed_objects, r.removed_keys, r.removed_temp),
        (1, 1, 0)
    );
    let after = s.stats().unwrap();
    assert_eq!(r.remaining_bytes, after.total_bytes());
    assert_eq!(r.freed_bytes, before.total_bytes() - after.total_bytes());
    assert!(r.remaining_bytes <= fits_two);
    assert!(
        r.to_string()
            .starts_with("removed 1 object, 1 key record and 0 temp files")
    );
}

#[test]
fn gc_within_budget_removes_nothing() {
    let (_d, s) = store();
    let a = s.put_object(b"a").unwrap();
    s.put_key(&key("a"), &record(&[("out", a)])).unwrap();
    let total = s.stats().unwrap().total_bytes();
    let r = s.gc(total).unwrap();
    assert_eq!(
        r,
        GcReport {
            remaining_bytes: total,
            ..GcReport::default()
        }
    );
    assert!(s.has_object(&a));
}

#[test]
fn gc_to_zero_empties_the_store() {
    let (_d, s) = store();
    let a = s.put_object(b"a").unwrap();
    s.put_key(&key("a"), &record(&[("out", a)])).unwrap();
    s.put_key(&key("empty"), &record(&[])).unwrap();
    let r = s.gc(0).unwrap();
    assert_eq!((r.removed_objects, r.removed_keys), (1, 1));
    // A record with no outputs references nothing, so it stays.
    let st = s.stats().unwrap();
    assert_eq!((st.objects, st.keys), (0, 1));
}

#[test]
fn gc_removes_keys_whose_file_copy_it_evicted() {
    let (_d, s) = store();
    let out = s.put_object(b"value").unwrap();
    let copy = s.put_object(&[9u8; 5000]).unwrap();
    let stranger = hash_bytes(b"file never stored");
    let mut with_copy = record(&[("out", out)]);
    with_copy.files.push(FileRef {
        path: "big.bin".into(),
        hash: copy,
    });
    let mut without_copy = record(&[("out", out)]);
    without_copy.files.push(FileRef {
        path: "other.bin".into(),
        hash: stranger,
    });
    s.put_key(&key("copy"), &with_copy).unwrap();
    s.put_key(&key("nocopy"), &without_copy).unwrap();
    filetime::set_file_mtime(s.object_path(&copy), ago(1000)).unwrap();

    s.gc(s.stats().unwrap().total_bytes() - 1).unwrap();
    assert!(!s.has_object(&copy));
    assert!(s.has_object(&out));
    assert_eq!(s.get_key(&key("copy")).unwrap(), None);
    assert_eq!(s.get_key(&key("nocopy")).unwrap(), Some(without_copy));
}

#[test]
fn touch_sets_times_to_now_and_skips_missing_files() {
    let (_d, s) = store();
    let a = s.put_object(b"a").unwrap();
    let rec = record(&[("out", a), ("gone", hash_bytes(b"gone"))]);
    s.put_key(&key("a"), &rec).unwrap();
    filetime::set_file_mtime(s.object_path(&a), ago(10_000)).unwrap();
    filetime::set_file_mtime(s.key_path(&key("a")), ago(10_000)).unwrap();
    s.touch(&key("a"), &rec).unwrap();
    let recent = SystemTime::now() - Duration::from_secs(60);
    for p in [s.object_path(&a), s.key_path(&key("a"))] {
        assert!(fs::metadata(&p).unwrap().modified().unwrap() > recent);
    }
    s.touch(&key("missing"), &rec).unwrap();
}

#[test]
fn concurrent_puts_of_the_same_object() {
    let (_d, s) = store();
    let bytes: Arc<Vec<u8>> = Arc::new(
        (0..8u32 << 20)
            .map(|i| (i.wrapping_mul(2_654_435_761) >> 24) as u8)
            .collect(),
    );
    let expected = hash_bytes(&bytes);
    std::thread::scope(|scope| {
        for _ in 0..2 {
            let bytes = Arc::clone(&bytes);
            let s = &s;
            scope.spawn(move || {
                for _ in 0..20 {
                    assert_eq!(s.put_object(&bytes).unwrap(), expected);
                }
            });
        }
    });
    assert_eq!(
        s.get_object(&expected).unwrap().as_deref(),
        Some(&bytes[..])
    );
    let st = s.stats().unwrap();
    assert_eq!((st.objects, st.temp_files), (1, 0));
    assert_eq!(s.corrupt_discarded(), 0);
}

#[test]
fn concurrent_puts_after_removal_rewrite_safely() {
    // Force real writes (not the "already present" shortcut) racing with each other.
    let (_d, s) = store();
    let bytes = vec![42u8; 1 << 20];
    let h = hash_bytes(&bytes);
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| {
                for _ in 0..20 {
                    let _ = fs::remove_file(s.object_path(&h));
                    s.put_object_hashed(&h, &bytes).unwrap();
                }
            });
        }
    });
    assert_eq!(s.get_object(&h).unwrap(), Some(bytes));
    assert_eq!(s.stats().unwrap().temp_files, 0);
}

#[test]
fn slow_write_hook_keeps_final_name_absent_until_done() {
    let (_d, mut s) = store();
    s.slow_write = Some(Duration::from_millis(1000));
    let bytes = vec![5u8; 10_000];
    let h = hash_bytes(&bytes);
    let final_path = s.object_path(&h);
    std::thread::scope(|scope| {
        let writer = scope.spawn(|| s.put_object(&bytes).unwrap());
        // Wait for the half-written temp file to show up (the writer then sleeps for 1 s).
        let deadline = std::time::Instant::now() + Duration::from_secs(10);
        let st = loop {
            let st = s.stats().unwrap();
            if st.temp_bytes == 5_000 || std::time::Instant::now() > deadline {
                break st;
            }
            std::thread::sleep(Duration::from_millis(5));
        };
        assert_eq!(
            (st.temp_files, st.temp_bytes),
            (1, 5_000),
            "half written, then paused"
        );
        assert!(
            !final_path.exists(),
            "the final name appears only after the rename"
        );
        assert_eq!(writer.join().unwrap(), h);
    });
    assert_eq!(s.get_object(&h).unwrap(), Some(bytes));
    assert_eq!(s.stats().unwrap().temp_files, 0);
}

#[test]
fn fault_env_is_read_at_open() {
    // The variable is not set in the test environment (set_var would race other tests).
    if std::env::var_os(FAULT_SLOW_WRITE_ENV).is_none() {
        let (_d, s) = store();
        assert_eq!(s.slow_write, None);
    }
}

#[test]
fn write_atomic_creates_parents_and_replaces() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a/b/c/out.txt");
    write_atomic(&path, b"first version, longer").unwrap();
    assert_eq!(fs::read(&path).unwrap(), b"first version, longer");
    write_atomic(&path, b"second").unwrap();
    assert_eq!(fs::read(&path).unwrap(), b"second");
    assert_eq!(files_under(dir.path()), vec![path]);
}

#[test]
fn error_messages_name_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let blocker = dir.path().join("file");
    fs::write(&blocker, b"x").unwrap();
    let err = Store::open(blocker.join("cache")).unwrap_err();
    assert!(matches!(err, StoreError::Io { .. }));
    assert!(
        err.to_string().contains(&blocker.display().to_string()),
        "{err}"
    );
}

#[test]
fn gc_removes_young_temp_files_of_dead_processes() {
    if !Path::new("/proc/self").exists() {
        return; // pids are checked on Linux only
    }
    let (_d, s) = store();
    let shard = s.root().join("keys/00");
    // Above Linux's largest pid (2^22): no such process.
    let dead = write_temp_file(&shard, ".tmp-4194305-0-0", b"killed");
    let r = s.gc(u64::MAX).unwrap();
    assert_eq!(r.removed_temp, 1);
    assert!(!dead.exists());
}
