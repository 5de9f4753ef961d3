//! Checks the screenshots `scripts/screenshot` takes of the real console under Xvfb (at
//! 1366×768, 1024×700 and 1920×1080): each the size asked for, not blank, the dark sweep
//! background in the middle, and walls drawn in cluster colours on it. Skips (and says so) when
//! SONARWALL_SCREENSHOT (the paths, separated by ':') is not set, as in a plain `cargo test`;
//! with `CI` set that is a failure (scripts/test defers it to scripts/screenshot, which sets it).

fn load(path: &str) -> (usize, usize, Vec<[u8; 4]>) {
    let f = std::fs::File::open(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut dec = png::Decoder::new(std::io::BufReader::new(f));
    dec.set_transformations(png::Transformations::EXPAND);
    let mut r = dec.read_info().unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut buf = vec![0; r.output_buffer_size().unwrap_or(0)];
    let info = r
        .next_frame(&mut buf)
        .unwrap_or_else(|e| panic!("{path}: {e}"));
    let ch = info.color_type.samples();
    let px = buf[..info.buffer_size()]
        .chunks(ch)
        .map(|c| {
            [
                c[0],
                c.get(1).copied().unwrap_or(c[0]),
                c.get(2).copied().unwrap_or(c[0]),
                255,
            ]
        })
        .collect();
    (info.width as usize, info.height as usize, px)
}

#[test]
fn the_console_screenshots_show_the_sweep() {
    let Ok(paths) = std::env::var("SONARWALL_SCREENSHOT") else {
        // scripts/test runs this again through scripts/screenshot, with the pictures.
        if std::env::var_os("SONARWALL_SCREENSHOT_LATER").is_some() {
            eprintln!("deferred: scripts/screenshot runs this with the pictures it takes");
            return;
        }
        assert!(
            std::env::var_os("CI").is_none(),
            "CI is set and SONARWALL_SCREENSHOT is not: the screenshots must be checked \
             (scripts/screenshot takes them and runs this test)"
        );
        eprintln!("SKIPPED: SONARWALL_SCREENSHOT not set (scripts/screenshot sets it)");
        return;
    };
    assert!(
        paths.split(':').any(|p| !p.is_empty()),
        "SONARWALL_SCREENSHOT names no picture"
    );
    for path in paths.split(':').filter(|p| !p.is_empty()) {
        check(path);
    }
}

/// The size a screenshot's name asks for (`console-1024x700.png`), 1366×768 for `console.png`.
fn expected_size(path: &str) -> (usize, usize) {
    let name = path.rsplit('/').next().unwrap_or(path);
    name.strip_prefix("console-")
        .and_then(|r| r.strip_suffix(".png"))
        .and_then(|r| r.split_once('x'))
        .and_then(|(w, h)| Some((w.parse().ok()?, h.parse().ok()?)))
        .unwrap_or((1366, 768))
}

fn check(path: &str) {
    let (w, h, px) = load(path);
    let (ew, eh) = expected_size(path);
    // The window is the size asked for (a pixel or two may go to the window manager).
    assert!(
        w.abs_diff(ew) <= 4 && h.abs_diff(eh) <= 4,
        "{path}: {w}×{h}, expected {ew}×{eh}"
    );
    // Not blank: many distinct colours and a real spread of brightness.
    let luma: Vec<f64> = px
        .iter()
        .map(|p| 0.3 * f64::from(p[0]) + 0.59 * f64::from(p[1]) + 0.11 * f64::from(p[2]))
        .collect();
    let mean = luma.iter().sum::<f64>() / luma.len() as f64;
    let sd = (luma.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / luma.len() as f64).sqrt();
    let distinct: std::collections::HashSet<[u8; 4]> = px.iter().step_by(7).copied().collect();
    assert!(
        sd > 8.0 && distinct.len() > 200,
        "looks blank: sd {sd:.1}, {} colours",
        distinct.len()
    );
    // The sweep sits between the tuning panel and the inspector: its centre region is dark, and
    // saturated overlay colours (walls, points) appear on it.
    let (x0, x1, y0, y1) = (w * 3 / 10, w * 7 / 10, h / 5, h * 4 / 5);
    let mut dark = 0;
    let mut vivid = 0;
    let mut total = 0;
    for y in y0..y1 {
        for x in x0..x1 {
            let p = px[y * w + x];
            let (mx, mn) = (p[0].max(p[1]).max(p[2]), p[0].min(p[1]).min(p[2]));
            total += 1;
            if mx < 60 {
                dark += 1;
            }
            if mx > 150 && mx - mn > 80 {
                vivid += 1;
            }
        }
    }
    assert!(
        dark * 2 > total,
        "the sweep background should dominate the centre ({dark}/{total} dark)"
    );
    assert!(
        vivid > 150,
        "walls and points should be drawn on the sweep ({vivid} vivid pixels)"
    );
    println!(
        "screenshot {path}: {w}×{h}, luma sd {sd:.1}, {} colours, {vivid} overlay pixels",
        distinct.len()
    );
}
