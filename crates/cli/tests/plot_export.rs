//! `exo plot` writes a figure of the expected size that is not blank, in each format, and
//! `exo export` writes one table per channel whose values read back to the logged bits.

use parquet::file::reader::{FileReader, SerializedFileReader};
use std::path::PathBuf;
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("exo-cli-plot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn log(name: &str, assist: bool) -> PathBuf {
    let path = tmp(name);
    exo_log::synthetic::write(&path, 3000, assist).unwrap();
    path
}

fn exo(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_exo"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn plot_writes_a_non_blank_png_of_the_expected_size() {
    let a = log("a.mcap", true);
    let b = log("b.mcap", false);
    let out = tmp("fig.png");
    let o = exo(&[
        "plot",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--from",
        "0.5",
        "--to",
        "2.5",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(&out).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (1600, 2000));
    // Not blank: many distinct colours and a good share of non-white pixels.
    let non_white = img.pixels().filter(|p| p.0 != [255, 255, 255]).count();
    assert!(non_white > 1600 * 2000 / 20, "{non_white} non-white pixels");
    let mut colours: Vec<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(colours.len() > 20, "{} colours", colours.len());
}

#[test]
fn plot_writes_svg_and_html_with_the_run_in_the_title() {
    let a = log("c.mcap", true);
    for ext in ["svg", "html"] {
        let out = tmp(&format!("fig.{ext}"));
        let o = exo(&["plot", a.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let text = std::fs::read_to_string(&out).unwrap();
        assert!(text.contains("<svg"), "{ext}");
        assert!(text.contains("Joint angles"), "{ext}");
        assert!(text.contains("c.mcap"), "{ext}: the title names the log");
        assert!(text.matches("<polyline").count() >= 8, "{ext}: lines drawn");
    }
    let bad = exo(&["plot", a.to_str().unwrap(), "--out", "x.gif"]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains(".png, .svg or .html"));
}

#[test]
fn export_writes_one_table_per_channel_with_exact_values() {
    let a = log("e.mcap", true);
    let contents = exo_log::read(&a).unwrap();
    let dir = tmp("tables");
    let o = exo(&[
        "export",
        a.to_str().unwrap(),
        "--format",
        "parquet",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for t in ["sensor", "torque", "diagnostics", "truth"] {
        let r = SerializedFileReader::new(
            std::fs::File::open(dir.join(format!("{t}.parquet"))).unwrap(),
        )
        .unwrap();
        assert_eq!(r.metadata().file_metadata().num_rows(), 3000, "{t}");
        let schema = r.metadata().file_metadata().schema_descr();
        assert_eq!(schema.column(0).name(), "time_s");
    }
    let csv_dir = tmp("csv");
    let o = exo(&[
        "export",
        a.to_str().unwrap(),
        "--out",
        csv_dir.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let text = std::fs::read_to_string(csv_dir.join("sensor.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "angle.right_knee")
        .unwrap();
    for (line, f) in lines.zip(&contents.sensors) {
        let v: f32 = line.split(',').nth(col).unwrap().parse().unwrap();
        assert_eq!(v.to_bits(), f.angle[3].to_bits(), "bit-exact through CSV");
    }
}
