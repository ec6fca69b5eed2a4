#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! Operator scripts are CSV: an optional header, comments, blank lines,
//! CRLF endings and quoted fields, and errors with line and column.

use missionc_runtime::sim::parse_script;

#[test]
fn a_header_line_is_read_as_column_names() {
    let s = parse_script("t,ux,uy\n0,1,0\n0.5,0,-1\n", 2).unwrap();
    assert_eq!(s, vec![(0.0, vec![1.0, 0.0]), (0.5, vec![0.0, -1.0])]);
    // The same without the header, with CRLF, quotes, comments and blanks.
    let t = "# recorded by hand\r\n\"0\", 1 ,0\r\n\r\n0.5,0,-1 # turn\r\n";
    assert_eq!(parse_script(t, 2).unwrap(), s);
    // A header with the wrong number of names says so.
    let e = parse_script("t,ux\n0,1,0\n", 2).unwrap_err();
    assert!(e.contains("line 1") && e.contains("column names"), "{e}");
}

#[test]
fn errors_name_the_line_and_the_column() {
    let e = parse_script("t,ux,uy\n0,1,0\n0.5,zero,0\n", 2).unwrap_err();
    assert!(
        e.contains("line 3, column 2") && e.contains("`zero`"),
        "{e}"
    );
    let e = parse_script("0,1,0\n0.5,1\n", 2).unwrap_err();
    assert!(e.contains("line 2") && e.contains("2 fields"), "{e}");
    let e = parse_script("0,1,inf\n", 2).unwrap_err();
    assert!(
        e.contains("line 1, column 3") && e.contains("not finite"),
        "{e}"
    );
    let e = parse_script("1,0,0\n0,0,0\n", 2).unwrap_err();
    assert!(
        e.contains("line 2") && e.contains("must not decrease"),
        "{e}"
    );
    // Only the first line may be a header.
    let e = parse_script("0,1,0\nt,ux,uy\n", 2).unwrap_err();
    assert!(e.contains("line 2, column 1"), "{e}");
}
