use std::cell::RefCell;

use eframe::egui;
use phong::load::InMemory;
use phong::view::View;
use phong::RenderOptions;
use phong_view::App;
use sha2::Digest;
use wasm_bindgen::prelude::*;
use wasm_bindgen::JsCast;

thread_local! {
    /// Files the page handed over, waiting for the next frame.
    static INBOX: RefCell<Vec<InMemory>> = const { RefCell::new(Vec::new()) };
    /// The running viewer's context, to wake it when files arrive.
    static CONTEXT: RefCell<Option<egui::Context>> = const { RefCell::new(None) };
}

/// What the address asks for.
struct Query {
    width: u32,
    height: u32,
    bench: u32,
}

fn query() -> Query {
    let params = web_sys::window()
        .and_then(|w| w.location().search().ok())
        .and_then(|s| web_sys::UrlSearchParams::new_with_str(&s).ok());
    let get = |k: &str| params.as_ref().and_then(|p| p.get(k));
    let number = |k: &str, default: u32, max: u32| {
        get(k).and_then(|v| v.parse::<u32>().ok()).filter(|v| (1..=max).contains(v)).unwrap_or(default)
    };
    Query { width: number("width", 960, 4096), height: number("height", 540, 4096), bench: number("bench", 0, 1000) }
}

fn body() -> Option<web_sys::HtmlElement> {
    web_sys::window()?.document()?.body()
}

fn set(name: &str, value: &str) {
    if let Some(b) = body() {
        let _ = b.set_attribute(name, value);
    }
}

fn unset(name: &str) {
    if let Some(b) = body() {
        let _ = b.remove_attribute(name);
    }
}

/// The viewer, with what the page needs around it.
struct Page {
    app: App,
    /// The last image reported through the attributes.
    reported: Option<Vec<u8>>,
    /// The last message reported.
    message: Option<String>,
    bench: u32,
}

impl eframe::App for Page {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        for files in INBOX.with(|i| std::mem::take(&mut *i.borrow_mut())) {
            self.app.open_files(&ctx, &files);
            match self.app.message() {
                Some(m) if !m.starts_with("opened") => set("data-phong-error", m),
                _ => unset("data-phong-error"),
            }
        }
        self.app.ui(ui, frame);
        self.report();
        let message = self.app.message().map(str::to_string);
        if message != self.message {
            match &message {
                Some(m) => set("data-phong-message", m),
                None => unset("data-phong-message"),
            }
            self.message = message;
        }
        // the pixel explained, for tests: `x,y:r,g,b`
        match &self.app.view().selected {
            Some(e) => {
                let [r, g, b] = e.rgb8;
                set("data-phong-explained", &format!("{},{}:{r},{g},{b}", e.x, e.y));
            }
            None => unset("data-phong-explained"),
        }
    }
}

impl Page {
    /// The attributes, when the image shown has changed.
    fn report(&mut self) {
        // (compared in place: copied only when it changed)
        match self.app.image() {
            Some(image) if self.reported.as_deref() != Some(&image.rgb[..]) => {}
            _ => return,
        }
        let Some(image) = self.app.image().cloned() else { return };
        let mut png = Vec::new();
        if phong::encode_image(&image.rgb, image.width, image.height, phong::ImageFormat::Png, &mut png).is_ok() {
            let hex: String = sha2::Sha256::digest(&png).iter().map(|b| format!("{b:02x}")).collect();
            set("data-phong-sha256", &hex);
        }
        set("data-phong-size", &format!("{}x{}", image.width, image.height));
        if self.bench > 0 {
            let ms = self.app.bench(self.bench as usize);
            set("data-phong-ms", &format!("{ms:.3}"));
        } else {
            set("data-phong-ms", &format!("{:.3}", self.app.last_ms()));
        }
        self.reported = Some(image.rgb);
        set("data-phong-ready", "1");
    }
}

/// Starts the viewer on the canvas `canvas_id`, on the built-in demo at the
/// address's size.
#[wasm_bindgen]
pub async fn start(canvas_id: String) -> Result<(), JsValue> {
    let q = query();
    let document = web_sys::window().and_then(|w| w.document()).ok_or("no document")?;
    let canvas: web_sys::HtmlCanvasElement = document
        .get_element_by_id(&canvas_id)
        .ok_or_else(|| format!("no canvas #{canvas_id}"))?
        .dyn_into()
        .map_err(|_| format!("#{canvas_id} is not a canvas"))?;
    let view = View::new(phong::demo::scene(q.width, q.height), RenderOptions::default());
    let page = Page { app: App::new(view, None), reported: None, message: None, bench: q.bench };
    eframe::WebRunner::new()
        .start(
            canvas,
            eframe::WebOptions::default(),
            Box::new(move |cc| {
                // dark, as the native viewer, whatever the browser prefers
                cc.egui_ctx.set_theme(egui::Theme::Dark);
                CONTEXT.with(|c| *c.borrow_mut() = Some(cc.egui_ctx.clone()));
                Ok(Box::new(page))
            }),
        )
        .await
}

/// Opens files the page read (picked, dropped or fetched): `names[i]` holds
/// `bytes[i]`; the scene or mesh among them is opened, the rest are the
/// files it names.
#[wasm_bindgen]
pub fn open_files(names: Vec<String>, bytes: Vec<js_sys::Uint8Array>) {
    let mut files = InMemory::new();
    for (name, b) in names.into_iter().zip(bytes) {
        files.insert(name, b.to_vec());
    }
    INBOX.with(|i| i.borrow_mut().push(files));
    CONTEXT.with(|c| {
        if let Some(ctx) = c.borrow().as_ref() {
            ctx.request_repaint();
        }
    });
}
