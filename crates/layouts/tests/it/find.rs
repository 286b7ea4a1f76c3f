//! `layouts::find`: paths, extra directories, `./layouts`, the embedded set, and what errors say.

use std::path::PathBuf;

use layouts::{find, FindError};

/// A fresh scratch directory for one test (removed by the caller).
fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("coach-layouts-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const WIDE: &str = "{'grid': '''XXPXXX\nO  2 O\nX1   X\nXDXSXX''', 'start_all_orders': []}";

#[test]
fn a_name_falls_back_to_the_embedded_set() {
    // Tests run in crates/layouts, which has no ./layouts directory.
    let l = find("cramped_room", &[]).unwrap();
    assert_eq!(l.origin, "builtin:cramped_room");
    assert_eq!((l.width, l.height), (5, 4));
}

#[test]
fn extra_dirs_come_first_and_in_order() {
    let a = scratch("order-a");
    let b = scratch("order-b");
    std::fs::write(b.join("cramped_room.layout"), WIDE).unwrap();
    std::fs::write(a.join("mine.layout"), WIDE).unwrap();
    std::fs::write(b.join("mine.layout"), "{'grid': 'broken'}").unwrap();

    let shadowed = find("cramped_room", &[a.clone(), b.clone()]).unwrap();
    assert_eq!(
        shadowed.width, 6,
        "a file on disk shadows the built-in layout"
    );
    assert_eq!(
        shadowed.origin,
        b.join("cramped_room.layout").display().to_string()
    );
    let mine = find("mine", &[a.clone(), b.clone()]).unwrap();
    assert_eq!(
        mine.origin,
        a.join("mine.layout").display().to_string(),
        "the first directory wins"
    );
    assert_eq!(mine.name, "mine");

    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

#[test]
fn paths_are_read_directly() {
    let d = scratch("paths");
    let good = d.join("wide.layout");
    std::fs::write(&good, WIDE).unwrap();
    let l = find(good.to_str().unwrap(), &[]).unwrap();
    assert_eq!((l.name.as_str(), l.width), ("wide", 6));

    // A path without the .layout suffix still counts as a path when the file exists.
    let plain = d.join("plainname");
    std::fs::write(&plain, WIDE).unwrap();
    assert_eq!(
        find(plain.to_str().unwrap(), &[]).unwrap().name,
        "plainname"
    );

    let bad = d.join("bad.layout");
    std::fs::write(&bad, "{\n 'grid': '''XXPXX\nO  2O\nX1  XX\nXDXSX'''}").unwrap();
    let e = find(bad.to_str().unwrap(), &[]).unwrap_err();
    assert!(matches!(e, FindError::Layout(_)));
    assert_eq!(
        e.to_string(),
        format!(
            "{}:4:1: grid row 3 has 6 cells, expected 5 (rows must all be as wide as row 1)",
            bad.display()
        )
    );

    let missing = d.join("missing.layout");
    let e = find(missing.to_str().unwrap(), &[]).unwrap_err();
    assert!(
        matches!(&e, FindError::Io { path, .. } if *path == missing),
        "{e:?}"
    );
    // The error says what it was doing; the OS error is its source, printed by the caller's chain.
    assert_eq!(
        e.to_string(),
        format!("cannot read layout file {}", missing.display())
    );
    let cause = std::error::Error::source(&e).and_then(|c| c.downcast_ref::<std::io::Error>());
    assert_eq!(
        cause.map(std::io::Error::kind),
        Some(std::io::ErrorKind::NotFound)
    );
    // Something ending in .layout is a path even when it does not exist, never a name.
    assert!(matches!(
        find("cramped_room.layout", &[]),
        Err(FindError::Io { .. })
    ));

    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn not_found_says_where_it_looked() {
    let d = scratch("notfound");
    let e = find("no_such_kitchen", std::slice::from_ref(&d)).unwrap_err();
    let FindError::NotFound { name, searched } = &e else {
        panic!("{e:?}")
    };
    assert_eq!(name, "no_such_kitchen");
    assert_eq!(
        searched,
        &[
            d.join("no_such_kitchen.layout").display().to_string(),
            PathBuf::from("layouts")
                .join("no_such_kitchen.layout")
                .display()
                .to_string()
        ]
    );
    let msg = e.to_string();
    assert!(
        msg.starts_with("no layout named 'no_such_kitchen': looked for "),
        "{msg}"
    );
    assert!(
        msg.contains("in the built-in set (") && msg.contains("cramped_room"),
        "{msg}"
    );
    let _ = std::fs::remove_dir_all(&d);
}
