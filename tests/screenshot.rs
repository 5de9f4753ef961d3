//! Checks the screenshot `scripts/screenshot` takes of the real console under Xvfb: not blank,
//! the dark sweep background in the middle, and walls drawn in cluster colours on it. Skips (and
//! says so) when SONARWALL_SCREENSHOT is not set, as in a plain `cargo test`.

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
fn the_console_screenshot_shows_the_sweep() {
    let Ok(path) = std::env::var("SONARWALL_SCREENSHOT") else {
        eprintln!("SKIPPED: SONARWALL_SCREENSHOT not set (scripts/screenshot sets it)");
        return;
    };
    let (w, h, px) = load(&path);
    assert!(w >= 1000 && h >= 600, "{w}×{h}");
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
