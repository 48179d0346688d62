//! `sim --plot`: what the picture shows, its size in pixels whatever the field, the formats
//! it can be written in, and where it goes.

use std::ffi::OsStr;

use crate::util::*;

/// A robot going to a ball on a field `length` metres long.
fn field_xml(length: f64) -> String {
    format!(
        r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" period="16ms" />
  <entity xsi:type="Entity" id="ball" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="robot" positionId="vision" />
  <strategy xsi:type="PotentialFieldsStrategy" id="go">
    <controlledRobot>robot</controlledRobot>
    <field xsi:type="FieldCircle" minWidth="0.2" maxWidth="100" powStart="-1" powEnd="-1">
      <dot><id>ball</id></dot>
    </field>
  </strategy>
  <simulation seed="1" fieldLength="{length}" fieldWidth="6">
    <place entity="robot" x="-2" y="-1" />
    <place entity="ball" x="1" y="1" />
  </simulation>
</application>
"#
    )
}

/// Width and height from a PNG's IHDR chunk (bytes 16..24, big-endian).
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    (be(&bytes[16..20]), be(&bytes[20..24]))
}

fn sim(file: &std::path::Path, extra: &[&OsStr]) -> std::process::Output {
    let mut args: Vec<&OsStr> = vec![
        "sim".as_ref(),
        file.as_os_str(),
        "--for".as_ref(),
        "2s".as_ref(),
    ];
    args.extend_from_slice(extra);
    easyrobots(args)
}

/// At the old 100 pixels per metre a 20 km field asked for a bitmap 2,000,060 pixels wide
/// (4 GB): the run hung. Now a 20 km field is refused where it is written (the loader's limit
/// is 500 m a side), and every field that loads, up to that limit, gives a picture of at most
/// 1280 × 800 pixels.
#[test]
fn a_20_km_field_is_refused_and_the_largest_field_plots_in_a_bounded_picture() {
    let file = TempFile::with("field.xml", &field_xml(20_000.0));
    let png = TempFile::new("field.png");
    let out = sim(file.path(), &["--plot".as_ref(), png.path().as_os_str()]);
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("fieldLength"), "{stderr}");
    assert!(stderr.contains("500"), "names the limit: {stderr}");
    assert!(
        !png.path().exists(),
        "no plot for a file that does not load"
    );

    for length in [9.0, 500.0] {
        let file = TempFile::with("field.xml", &field_xml(length));
        let png = TempFile::new("field.png");
        let out = sim(file.path(), &["--plot".as_ref(), png.path().as_os_str()]);
        assert_eq!(out.status.code(), Some(0), "{length} m: {}", describe(&out));
        let (w, h) = png_size(&std::fs::read(png.path()).expect("the plot was written"));
        assert!(
            w <= 1280 && h <= 800 && w >= 400 && h >= 300,
            "{length} m: {w} × {h}"
        );
    }
}

#[test]
fn a_plot_extension_the_plotter_cannot_write_is_a_usage_error_before_the_run() {
    let file = TempFile::with("field.xml", &field_xml(9.0));
    for name in ["plot.pdf", "plot"] {
        let plot = TempFile::new(name);
        let trace = TempFile::new("never.jsonl");
        let out = sim(
            file.path(),
            &[
                "--plot".as_ref(),
                plot.path().as_os_str(),
                "--trace".as_ref(),
                trace.path().as_os_str(),
            ],
        );
        assert_eq!(out.status.code(), Some(2), "{name}: {}", describe(&out));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(".svg or .png"), "{name}: {stderr}");
        // Before the run: no summary, no trace, no plot.
        assert!(out.stdout.is_empty(), "{name}: it ran: {}", describe(&out));
        assert!(!trace.path().exists() && !plot.path().exists(), "{name}");
    }
}

#[test]
fn plots_and_traces_go_into_directories_that_did_not_exist() {
    let file = TempFile::with("field.xml", &field_xml(9.0));
    let dir = temp_path("outputs");
    let plot = dir.join("plots/run.svg");
    let trace = dir.join("traces/run.jsonl");
    let out = sim(
        file.path(),
        &[
            "--plot".as_ref(),
            plot.as_os_str(),
            "--trace".as_ref(),
            trace.as_os_str(),
        ],
    );
    let written = (plot.exists(), trace.exists());
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    assert_eq!(written, (true, true));
}

/// The SVG names the file, the simulated time and the seed in its title, labels its axes in
/// metres, and its legend names every entity and the markers.
#[test]
fn a_plot_explains_itself() {
    let chase = example("chase.xml");
    let svg = TempFile::new("chase.svg");
    let out = sim(
        &chase,
        &[
            "--seed".as_ref(),
            "9".as_ref(),
            "--plot".as_ref(),
            svg.path().as_os_str(),
        ],
    );
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    let svg = std::fs::read_to_string(svg.path()).expect("the plot was written");
    let texts = svg_texts(&svg);
    let title = format!("{} — 2 s simulated, seed 9", chase.display());
    for want in [
        title.as_str(),
        "x (m)",
        "y (m)",
        "striker",
        "ball",
        "start",
        "end",
    ] {
        assert!(texts.iter().any(|t| t == want), "no {want:?} in {texts:?}");
    }
    // Ticks in metres along x: the field is 9 m long, so -4 … 4 are all on the axis.
    for tick in ["-4", "-2", "0", "2", "4"] {
        assert!(
            texts.iter().any(|t| t == tick),
            "no tick {tick} in {texts:?}"
        );
    }
}

/// The contents of every `<text>` element, trimmed.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|rest| {
            let body = rest.split_once('>')?.1;
            Some(body.split("</text>").next()?.trim().to_owned())
        })
        .collect()
}

/// A PNG has its text drawn from the bundled font: the title strip, white but for the title,
/// has dark pixels.
#[test]
fn a_png_has_text() {
    let chase = example("chase.xml");
    let file = TempFile::new("chase.png");
    let out = sim(&chase, &["--plot".as_ref(), file.path().as_os_str()]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    let bytes = std::fs::read(file.path()).expect("the plot was written");
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .expect("a PNG that decodes");
    let mut pixels = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut pixels).expect("one frame");
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let strip = &pixels[..info.width as usize * 3 * 40];
    let dark = strip
        .chunks(3)
        .filter(|p| p.iter().all(|&c| c < 100))
        .count();
    assert!(dark > 100, "{dark} dark pixels in the title strip");
}
