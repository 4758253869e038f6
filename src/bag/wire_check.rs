//! A length check of serialised ROS 1 messages before they are decoded: every array
//! and string length must fit in the bytes that are left. rosrust's decoder reserves
//! the memory a length announces before reading it, so a corrupt length could ask for
//! gigabytes; this walk turns that into an error.

/// Reads lengths and skips fields of one serialised message.
struct Walk<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Walk<'_> {
    fn left(&self) -> usize {
        self.data.len() - self.pos
    }

    fn skip(&mut self, n: usize, what: &str) -> Result<(), String> {
        if n > self.left() {
            return Err(format!(
                "{what}: needs {n} bytes at byte {}, {} left",
                self.pos,
                self.left()
            ));
        }
        self.pos += n;
        Ok(())
    }

    fn count(&mut self, element_size: usize, what: &str) -> Result<usize, String> {
        let at = self.pos;
        self.skip(4, what)?;
        let bytes: [u8; 4] = self.data[at..at + 4]
            .try_into()
            .map_err(|_| what.to_owned())?;
        let n = u32::from_le_bytes(bytes) as usize;
        if n.saturating_mul(element_size.max(1)) > self.left() {
            return Err(format!(
                "{what}: length {n} at byte {at} does not fit in the {} bytes left",
                self.left()
            ));
        }
        Ok(n)
    }

    fn string(&mut self, what: &str) -> Result<(), String> {
        let n = self.count(1, what)?;
        self.skip(n, what)
    }

    fn array(
        &mut self,
        min_element_size: usize,
        what: &str,
        mut element: impl FnMut(&mut Self) -> Result<(), String>,
    ) -> Result<(), String> {
        let n = self.count(min_element_size, what)?;
        for _ in 0..n {
            element(self)?;
        }
        Ok(())
    }

    fn f64_array(&mut self, what: &str) -> Result<(), String> {
        let n = self.count(8, what)?;
        self.skip(8 * n, what)
    }

    fn header(&mut self) -> Result<(), String> {
        self.skip(12, "header.seq/stamp")?;
        self.string("header.frame_id")
    }
}

/// Checks that `data` has the layout of a message of type `kind` (one of the types
/// the replay reads), with no bytes left over.
///
/// # Errors
/// What does not fit, with its byte offset; or an unknown `kind`.
pub(crate) fn check(kind: &str, data: &[u8]) -> Result<(), String> {
    let mut w = Walk { data, pos: 0 };
    match kind {
        "sensor_msgs/JointState" => {
            w.header()?;
            w.array(4, "name", |w| w.string("name[i]"))?;
            w.f64_array("position")?;
            w.f64_array("velocity")?;
            w.f64_array("effort")?;
        }
        "tf2_msgs/TFMessage" => w.array(76, "transforms", |w| {
            w.header()?;
            w.string("child_frame_id")?;
            w.skip(56, "transform")
        })?,
        "std_msgs/String" => w.string("data")?,
        "std_msgs/Float64" => w.skip(8, "data")?,
        "geometry_msgs/Twist" => w.skip(48, "linear/angular")?,
        "geometry_msgs/PoseStamped" => {
            w.header()?;
            w.skip(56, "pose")?;
        }
        "std_msgs/Float64MultiArray" => {
            w.array(12, "layout.dim", |w| {
                w.string("label")?;
                w.skip(8, "size/stride")
            })?;
            w.skip(4, "layout.data_offset")?;
            w.f64_array("data")?;
        }
        "diagnostic_msgs/DiagnosticArray" => {
            w.header()?;
            w.array(17, "status", |w| {
                w.skip(1, "level")?;
                w.string("name")?;
                w.string("message")?;
                w.string("hardware_id")?;
                w.array(8, "values", |w| {
                    w.string("key")?;
                    w.string("value")
                })
            })?;
        }
        "visualization_msgs/MarkerArray" => w.array(154, "markers", |w| {
            w.header()?;
            w.string("ns")?;
            // id, type, action; pose; scale; color; lifetime; frame_locked
            w.skip(12 + 56 + 24 + 16 + 8 + 1, "id..frame_locked")?;
            let points = w.count(24, "points")?;
            w.skip(24 * points, "points")?;
            let colors = w.count(16, "colors")?;
            w.skip(16 * colors, "colors")?;
            w.string("text")?;
            w.string("mesh_resource")?;
            w.skip(1, "mesh_use_embedded_materials")
        })?,
        other => return Err(format!("no layout check for message type {other}")),
    }
    match w.left() {
        0 => Ok(()),
        n => Err(format!("{n} bytes left over after the message")),
    }
}
