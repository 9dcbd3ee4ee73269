//! Files in and out: the one way reflet opens what it reads and writes what it makes.
//!
//! **Reading.** Every file a scene names (meshes, MTL files, glTF buffers, textures, environment
//! images) is found by [`Inputs::resolve`] and read by [`Inputs::read`]; a file the user names
//! directly (the scene, a checkpoint to resume) by [`read_regular`]. Both
//! * open without blocking and without following a final symbolic link, then refuse what is not a
//!   regular file (a FIFO, a device such as `/dev/zero`, a folder), so nothing is read forever or waits
//!   forever;
//! * read no more than the size the file had when opened, and first reserve it in the memory budget
//!   ([`crate::resources::MemoryBudget`]);
//! * remember the file read (device and inode, [`FileId`]), so that no output can replace it.
//!
//! [`Inputs::resolve`] keeps a scene inside its folder: a reference is a relative path (absolute ones
//! are refused), percent-decoded by the caller where the format says so (glTF URIs), joined to the
//! folder of the file that names it, and resolved through every symbolic link; the result must lie
//! inside the scene's folder, unless the user allowed reading outside it (`--allow-outside`).
//!
//! **Writing.** [`write_atomically`] writes a file so that its path holds either the previous whole
//! file or the new whole one, whatever happens: the content goes to a temporary file created beside
//! it (by the `tempfile` crate: an unpredictable name, created with `O_EXCL`, never through a link),
//! is flushed to disk, renamed over the path, and the folder is flushed. It writes only to new paths
//! or regular files. [`check_output`] refuses, before any work, an output that is not a regular file or
//! that is (by device and inode, not by name) a file the render reads.

use crate::resources::{BudgetError, MemoryBudget};
use std::fmt;
use std::fs::File;
use std::io::{self, BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// A file's identity: its device and inode (on Unix; elsewhere its canonical path), and the path it
/// was read by, for messages.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FileId {
    /// The device holding the file.
    pub device: u64,
    /// Its inode number.
    pub inode: u64,
    /// The path it was opened by.
    pub path: PathBuf,
}

impl FileId {
    /// The identity of the open file `file`, found at `path`.
    pub fn of(file: &File, path: &Path) -> io::Result<FileId> {
        let meta = file.metadata()?;
        Ok(Self::from_metadata(&meta, path))
    }

    /// The identity of what `path` names (following links), if it exists.
    pub fn of_path(path: &Path) -> Option<FileId> {
        std::fs::metadata(path).ok().map(|m| Self::from_metadata(&m, path))
    }

    #[cfg(unix)]
    fn from_metadata(meta: &std::fs::Metadata, path: &Path) -> FileId {
        use std::os::unix::fs::MetadataExt;
        FileId { device: meta.dev(), inode: meta.ino(), path: path.to_owned() }
    }

    #[cfg(not(unix))]
    fn from_metadata(_: &std::fs::Metadata, path: &Path) -> FileId {
        // No inode: the canonical path stands for the file, hashed.
        use std::hash::{Hash, Hasher};
        let canonical = path.canonicalize().unwrap_or_else(|_| path.to_owned());
        let mut h = std::collections::hash_map::DefaultHasher::new();
        canonical.hash(&mut h);
        FileId { device: 0, inode: h.finish(), path: path.to_owned() }
    }

    /// Whether `self` and `other` are the same file.
    pub fn same_file(&self, other: &FileId) -> bool {
        (self.device, self.inode) == (other.device, other.inode)
    }
}

/// Why an input could not be read.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum InputError {
    /// Nothing at the path.
    NotFound {
        /// The path looked at.
        path: PathBuf,
    },
    /// An absolute path in a scene or a file it names.
    Absolute {
        /// The reference as written.
        reference: PathBuf,
    },
    /// A reference that leads out of the scene's folder.
    Outside {
        /// The path it names (folder and reference joined).
        path: PathBuf,
        /// Where it leads once links and `..` are resolved.
        resolved: PathBuf,
        /// The scene's folder.
        root: PathBuf,
    },
    /// A FIFO, a device, a folder, a socket.
    NotRegular {
        /// The path.
        path: PathBuf,
        /// What it is instead ("a FIFO (named pipe)", "a character device").
        kind: &'static str,
    },
    /// Reading it would exceed the memory budget.
    TooLarge {
        /// The path.
        path: PathBuf,
        /// Why.
        error: BudgetError,
    },
    /// The system refused (permissions, an I/O error).
    Io {
        /// The path.
        path: PathBuf,
        /// The system's message.
        message: String,
    },
    /// The load was cancelled (a signal).
    Cancelled,
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            InputError::NotFound { path } => write!(f, "{} does not exist", path.display()),
            InputError::Absolute { reference } => write!(f, "{} is an absolute path", reference.display()),
            InputError::Outside { path, resolved, root } => write!(
                f,
                "{} leads to {}, outside the scene's folder {}",
                path.display(),
                resolved.display(),
                root.display()
            ),
            InputError::NotRegular { path, kind } => write!(f, "{} is {kind}, not a regular file", path.display()),
            InputError::TooLarge { path, error } => write!(f, "{}: {error}", path.display()),
            InputError::Io { path, message } => write!(f, "cannot read {}: {message}", path.display()),
            InputError::Cancelled => write!(f, "loading was cancelled"),
        }
    }
}

impl std::error::Error for InputError {}

impl InputError {
    /// The same error about `path` (the name the user gave rather than where it led).
    fn named(self, path: &Path) -> InputError {
        let path = path.to_owned();
        match self {
            InputError::NotFound { .. } => InputError::NotFound { path },
            InputError::NotRegular { kind, .. } => InputError::NotRegular { path, kind },
            InputError::TooLarge { error, .. } => InputError::TooLarge { path, error },
            InputError::Io { message, .. } => InputError::Io { path, message },
            other => other,
        }
    }

    /// What to do about it.
    pub fn help(&self) -> String {
        match self {
            InputError::NotFound { .. } => "check the path (relative paths start from the folder of the file naming them)".into(),
            InputError::Absolute { .. } | InputError::Outside { .. } => "reflet reads only files inside the scene's folder: copy the file there and name it by a relative path, or allow reading outside (`reflet render --allow-outside`) if you trust the scene".into(),
            InputError::NotRegular { .. } => "give the path of a regular file".into(),
            InputError::TooLarge { .. } => "free memory, raise --max-memory, or use a smaller file".into(),
            InputError::Io { .. } => "check the file's permissions".into(),
            InputError::Cancelled => "nothing to do: it was asked for".into(),
        }
    }

    /// Whether the error is that the file does not exist.
    pub fn is_not_found(&self) -> bool {
        matches!(self, InputError::NotFound { .. })
    }
}

/// What a file is when it is not a regular file.
fn kind_of(ty: std::fs::FileType) -> Option<&'static str> {
    if ty.is_file() {
        return None;
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ty.is_fifo() {
            return Some("a FIFO (named pipe)");
        }
        if ty.is_char_device() {
            return Some("a character device");
        }
        if ty.is_block_device() {
            return Some("a block device");
        }
        if ty.is_socket() {
            return Some("a socket");
        }
    }
    Some(if ty.is_dir() {
        "a folder"
    } else if ty.is_symlink() {
        "a symbolic link"
    } else {
        "a special file"
    })
}

/// Opens `path` for reading if it is a regular file: without blocking (a FIFO would wait for a
/// writer in `open` itself) and, with `follow_links` false, refusing a final symbolic link. Returns the
/// file, its size when opened, and its identity.
pub fn open_regular(path: &Path, follow_links: bool) -> Result<(File, u64, FileId), InputError> {
    let io_error = |e: io::Error| match e.kind() {
        io::ErrorKind::NotFound => InputError::NotFound { path: path.to_owned() },
        _ => InputError::Io { path: path.to_owned(), message: e.to_string() },
    };
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        let nofollow = if follow_links { 0 } else { libc::O_NOFOLLOW };
        options.custom_flags(libc::O_NONBLOCK | nofollow);
    }
    let file = match options.open(path) {
        Ok(f) => f,
        // O_NOFOLLOW on a link: ELOOP; say what it is.
        Err(e) if !follow_links && e.raw_os_error() == Some(libc_eloop()) => {
            return Err(InputError::NotRegular { path: path.to_owned(), kind: "a symbolic link" });
        }
        Err(e) => return Err(io_error(e)),
    };
    let meta = file.metadata().map_err(io_error)?;
    if let Some(kind) = kind_of(meta.file_type()) {
        return Err(InputError::NotRegular { path: path.to_owned(), kind });
    }
    let id = FileId::from_metadata(&meta, path);
    Ok((file, meta.len(), id))
}

#[cfg(unix)]
fn libc_eloop() -> i32 {
    libc::ELOOP
}

#[cfg(not(unix))]
fn libc_eloop() -> i32 {
    -1
}

/// Reads the regular file `path` whole: no more than its size when opened, reserved first in
/// `budget`. Returns the bytes and the file's identity.
pub fn read_regular(path: &Path, budget: &MemoryBudget) -> Result<(Vec<u8>, FileId), InputError> {
    read_opened(path, true, budget)
}

fn read_opened(path: &Path, follow_links: bool, budget: &MemoryBudget) -> Result<(Vec<u8>, FileId), InputError> {
    let (file, size, id) = open_regular(path, follow_links)?;
    budget
        .reserve(&format!("reading {}", path.display()), size)
        .map_err(|error| InputError::TooLarge { path: path.to_owned(), error })?;
    let mut bytes = Vec::with_capacity(size as usize);
    file.take(size)
        .read_to_end(&mut bytes)
        .map_err(|e| InputError::Io { path: path.to_owned(), message: e.to_string() })?;
    Ok((bytes, id))
}

/// The files a scene may read, and what it read: the scene's folder (references must stay inside it
/// unless reading outside is allowed), the memory budget reads and decoding count against, the
/// cancellation flag loading checks, and the identity of every file read.
#[derive(Debug)]
pub struct Inputs {
    root: PathBuf,
    allow_outside: bool,
    budget: MemoryBudget,
    cancel: Arc<AtomicBool>,
    read: Mutex<Vec<FileId>>,
}

impl Inputs {
    /// Inputs of a scene in the folder `root`, kept inside it, without a memory limit.
    pub fn new(root: &Path) -> Inputs {
        let root = if root.as_os_str().is_empty() { Path::new(".") } else { root };
        let canonical = root.canonicalize().unwrap_or_else(|_| root.to_owned());
        Inputs {
            root: canonical,
            allow_outside: false,
            budget: MemoryBudget::unlimited(),
            cancel: Arc::new(AtomicBool::new(false)),
            read: Mutex::new(Vec::new()),
        }
    }

    /// Whether references may lead outside the scene's folder (absolute paths included).
    pub fn allow_outside(mut self, allow: bool) -> Self {
        self.allow_outside = allow;
        self
    }

    /// The memory budget reads and decoded images count against.
    pub fn with_budget(mut self, budget: MemoryBudget) -> Self {
        self.budget = budget;
        self
    }

    /// The flag that cancels loading when raised.
    pub fn with_cancel(mut self, cancel: Arc<AtomicBool>) -> Self {
        self.cancel = cancel;
        self
    }

    /// The scene's folder, canonical.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Whether references may lead outside the scene's folder.
    pub fn outside_allowed(&self) -> bool {
        self.allow_outside
    }

    /// The memory budget.
    pub fn budget(&self) -> &MemoryBudget {
        &self.budget
    }

    /// `Err(Cancelled)` once the cancellation flag is raised.
    pub fn check_cancelled(&self) -> Result<(), InputError> {
        if self.cancel.load(Ordering::Relaxed) { Err(InputError::Cancelled) } else { Ok(()) }
    }

    /// The file `reference` names, relative to the folder `dir` (that of the file naming it): the
    /// joined path, once checked to lead, through links and `..`, inside the scene's folder (unless
    /// reading outside is allowed); absolute references are refused. The joined path is what messages
    /// show and what the file's own references are relative to. A reference that names nothing is
    /// `NotFound` with the joined path.
    pub fn resolve(&self, dir: &Path, reference: &Path) -> Result<PathBuf, InputError> {
        if reference.is_absolute() && !self.allow_outside {
            return Err(InputError::Absolute { reference: reference.to_owned() });
        }
        let joined = if dir.as_os_str().is_empty() || dir == Path::new(".") {
            reference.to_owned()
        } else {
            dir.join(reference)
        };
        self.locate(&joined)?;
        Ok(joined)
    }

    /// Where `path` leads, through links and `..`, if that is inside the scene's folder (or reading
    /// outside is allowed).
    pub fn locate(&self, path: &Path) -> Result<PathBuf, InputError> {
        let resolved = path.canonicalize().map_err(|e| match e.kind() {
            io::ErrorKind::NotFound => InputError::NotFound { path: path.to_owned() },
            _ => InputError::Io { path: path.to_owned(), message: e.to_string() },
        })?;
        if !self.allow_outside && !resolved.starts_with(&self.root) {
            return Err(InputError::Outside { path: path.to_owned(), resolved, root: self.root.clone() });
        }
        Ok(resolved)
    }

    /// Reads the file at `path` whole, once [`Inputs::locate`] finds it inside the scene's folder: the
    /// place it leads to is opened without following a link (none is left, unless one was planted
    /// since), and read as [`read_regular`] does. Remembers it.
    pub fn read(&self, path: &Path) -> Result<Vec<u8>, InputError> {
        self.check_cancelled()?;
        let real = self.locate(path)?;
        let (bytes, id) = read_opened(&real, false, &self.budget).map_err(|e| e.named(path))?;
        self.remember(FileId { path: path.to_owned(), ..id });
        Ok(bytes)
    }

    /// Notes a file read by other means (the scene file itself).
    pub fn remember(&self, id: FileId) {
        let mut read = self.read.lock().unwrap_or_else(|e| e.into_inner());
        if !read.iter().any(|r| r.same_file(&id)) {
            read.push(id);
        }
    }

    /// Every file read so far, each once, in the order first read.
    pub fn files_read(&self) -> Vec<FileId> {
        self.read.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }
}

/// An output reflet refuses to write.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}: {message} (help: {help})", path.display())]
pub struct OutputError {
    /// The output path.
    pub path: PathBuf,
    /// What is wrong.
    pub message: String,
    /// What to do.
    pub help: String,
}

/// Refuses, before any work, an output path `path` (`what`: "the image", "the checkpoint") whose
/// folder does not exist, that names something other than a regular file (a FIFO, a device, a link,
/// a folder), or that is one of the files `inputs` (compared by device and inode).
pub fn check_output(path: &Path, what: &str, inputs: &[FileId]) -> Result<(), OutputError> {
    let refuse = |message: String, help: &str| OutputError { path: path.to_owned(), message, help: help.to_owned() };
    let dir = folder_of(path);
    if !dir.is_dir() {
        return Err(refuse(format!("the folder {} does not exist", dir.display()), "create it first"));
    }
    let meta = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(refuse(format!("cannot look at {what}'s path: {e}"), "check the folder's permissions")),
    };
    if let Some(kind) = kind_of(meta.file_type()) {
        return Err(refuse(
            format!("{what} would replace {kind}; reflet writes only regular files or new paths"),
            "name a new file or an existing regular one",
        ));
    }
    let id = FileId::from_metadata(&meta, path);
    if let Some(input) = inputs.iter().find(|i| i.same_file(&id)) {
        return Err(refuse(
            format!("{what} would replace {}, one of the files this run reads", input.path.display()),
            "name another output file",
        ));
    }
    Ok(())
}

/// The folder holding `path` (`.` for a bare file name).
pub fn folder_of(path: &Path) -> &Path {
    path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."))
}

/// Temporary files being written now, removed by [`remove_temporaries`] when a process must exit at
/// once (a second Ctrl-C).
static TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Removes every temporary file a [`write_atomically`] in progress is writing: for a signal handler
/// about to exit the process, which would leave them behind.
pub fn remove_temporaries() {
    let list = TEMPORARIES.lock().unwrap_or_else(|e| e.into_inner());
    for tmp in list.iter() {
        let _ = std::fs::remove_file(tmp);
    }
}

/// The temporary files being written now (for tests and signal handlers).
pub fn temporaries() -> Vec<PathBuf> {
    TEMPORARIES.lock().unwrap_or_else(|e| e.into_inner()).clone()
}

/// The longest file name most file systems take (NAME_MAX).
const NAME_MAX: usize = 255;
/// Random characters in a temporary file's name.
const RANDOM_CHARS: usize = 8;

/// Writes a file so that `path` holds either its previous content or the whole new one, even if the
/// process is killed or the machine loses power: `fill` writes into a temporary file created beside
/// `path` (`.NAME.XXXXXXXX.tmp`, an unpredictable name, `O_EXCL`, mode 0666 less the umask), which
/// is flushed to disk (`fsync`), renamed over `path`, and the folder is flushed too so that the rename
/// itself is durable. On failure the temporary file is removed (a `kill -9` leaves it behind: its
/// name says what it was). `path` must be a new path or a regular file.
pub fn write_atomically(path: &Path, fill: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>) -> io::Result<()> {
    match std::fs::symlink_metadata(path) {
        Ok(meta) => {
            if let Some(kind) = kind_of(meta.file_type()) {
                return Err(io::Error::new(
                    io::ErrorKind::InvalidInput,
                    format!("it is {kind}; reflet writes only regular files or new paths"),
                ));
            }
        }
        Err(e) if e.kind() == io::ErrorKind::NotFound => {}
        Err(e) => return Err(e),
    }
    let dir = folder_of(path);
    let prefix = temporary_prefix(path);
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".tmp").rand_bytes(RANDOM_CHARS);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let tmp = builder.tempfile_in(dir)?;
    let tmp_path = tmp.path().to_owned();
    TEMPORARIES.lock().unwrap_or_else(|e| e.into_inner()).push(tmp_path.clone());
    let result = (|| {
        let (file, temp_path) = tmp.into_parts();
        let mut out = BufWriter::with_capacity(1 << 20, file);
        let filled = fill(&mut out).and_then(|()| out.flush());
        let file = match filled {
            Ok(()) => out.into_inner().map_err(|e| e.into_error())?,
            Err(e) => return Err(e),
        };
        file.sync_all()?;
        drop(file);
        temp_path.persist(path).map_err(|e| e.error)?;
        sync_folder(dir);
        Ok(())
    })();
    // On failure the TempPath (dropped inside the closure) has removed the file.
    TEMPORARIES.lock().unwrap_or_else(|e| e.into_inner()).retain(|p| p != &tmp_path);
    result
}

/// `.NAME.` for the temporary file of `path`, NAME cut so that `.NAME.XXXXXXXX.tmp` fits in NAME_MAX.
fn temporary_prefix(path: &Path) -> std::ffi::OsString {
    let name = path.file_name().unwrap_or_default();
    let room = NAME_MAX - (1 + 1 + RANDOM_CHARS + ".tmp".len());
    let mut prefix = std::ffi::OsString::from(".");
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        let bytes = name.as_bytes();
        prefix.push(std::ffi::OsStr::from_bytes(&bytes[..bytes.len().min(room)]));
    }
    #[cfg(not(unix))]
    {
        let lossy = name.to_string_lossy();
        let mut cut = lossy.len().min(room);
        while !lossy.is_char_boundary(cut) {
            cut -= 1;
        }
        prefix.push(&lossy[..cut]);
    }
    prefix.push(".");
    prefix
}

/// Flushes the folder `dir`, making a rename in it durable (best effort: not every system or file
/// system lets a folder be opened or synced).
fn sync_folder(dir: &Path) {
    #[cfg(unix)]
    if let Ok(dir) = File::open(dir) {
        let _ = dir.sync_all();
    }
    #[cfg(not(unix))]
    let _ = dir;
}

/// Writes `bytes` to `path` atomically ([`write_atomically`]).
pub fn write_bytes_atomically(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomically(path, |out| out.write_all(bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("reflet-io-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn references_stay_inside_the_folder() {
        let dir = temp_dir("resolve");
        std::fs::create_dir_all(dir.join("scene/sub")).unwrap();
        std::fs::write(dir.join("scene/sub/a.obj"), "x").unwrap();
        std::fs::write(dir.join("outside.obj"), "x").unwrap();
        let inputs = Inputs::new(&dir.join("scene"));
        let root = dir.join("scene");
        assert!(inputs.resolve(&root, Path::new("sub/a.obj")).is_ok());
        assert!(inputs.resolve(&root.join("sub"), Path::new("../sub/./a.obj")).is_ok());
        assert!(matches!(inputs.resolve(&root, Path::new("../outside.obj")), Err(InputError::Outside { .. })));
        assert!(matches!(inputs.resolve(&root, Path::new("/etc/passwd")), Err(InputError::Absolute { .. })));
        assert!(matches!(inputs.resolve(&root, Path::new("nothing.obj")), Err(InputError::NotFound { .. })));
        #[cfg(unix)]
        {
            // A link inside the folder that leads out of it.
            std::os::unix::fs::symlink(dir.join("outside.obj"), root.join("link.obj")).unwrap();
            assert!(matches!(inputs.resolve(&root, Path::new("link.obj")), Err(InputError::Outside { .. })));
            std::os::unix::fs::symlink(root.join("sub/a.obj"), root.join("inner.obj")).unwrap();
            assert!(inputs.resolve(&root, Path::new("inner.obj")).is_ok());
        }
        let open = Inputs::new(&root).allow_outside(true);
        assert!(open.resolve(&root, Path::new("../outside.obj")).is_ok());
        assert!(open.resolve(&root, Path::new("/etc/hostname")).is_ok() || !Path::new("/etc/hostname").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn special_files_are_refused_without_blocking() {
        let dir = temp_dir("special");
        let fifo = dir.join("fifo");
        let status = std::process::Command::new("mkfifo").arg(&fifo).status().unwrap();
        assert!(status.success());
        let budget = MemoryBudget::unlimited();
        let e = read_regular(&fifo, &budget).unwrap_err();
        assert!(e.to_string().ends_with("is a FIFO (named pipe), not a regular file"), "{e}");
        let e = read_regular(Path::new("/dev/zero"), &budget).unwrap_err();
        assert!(e.to_string().contains("a character device"), "{e}");
        assert!(read_regular(&dir, &budget).unwrap_err().to_string().contains("a folder"));
        // Outputs: a FIFO is not replaced.
        let e = check_output(&fifo, "the image", &[]).unwrap_err();
        assert!(e.message.contains("would replace a FIFO"), "{e}");
        assert!(write_bytes_atomically(&fifo, b"x").is_err());
        use std::os::unix::fs::FileTypeExt;
        assert!(std::fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn reads_count_against_the_budget_and_are_remembered() {
        let dir = temp_dir("budget");
        std::fs::write(dir.join("a.bin"), vec![7u8; 1000]).unwrap();
        let inputs = Inputs::new(&dir).with_budget(MemoryBudget::new(1500, "test"));
        let a = inputs.resolve(&dir, Path::new("a.bin")).unwrap();
        assert_eq!(inputs.read(&a).unwrap().len(), 1000);
        let e = inputs.read(&a).unwrap_err();
        assert!(matches!(e, InputError::TooLarge { .. }), "{e}");
        assert_eq!(inputs.files_read().len(), 1);
        let id = FileId::of_path(&dir.join("a.bin")).unwrap();
        let e = check_output(&dir.join("a.bin"), "the image", &inputs.files_read()).unwrap_err();
        assert!(e.message.contains("one of the files this run reads"), "{e}");
        assert!(inputs.files_read()[0].same_file(&id));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn atomic_writes_replace_whole_files_and_leave_no_temporary() {
        let dir = temp_dir("atomic");
        let path = dir.join("out.txt");
        write_bytes_atomically(&path, b"first").unwrap();
        write_bytes_atomically(&path, b"second").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
        // A failing fill keeps the previous content and removes its temporary file.
        let e = write_atomically(&path, |out| {
            out.write_all(b"half")?;
            Err(io::Error::other("disk full"))
        });
        assert!(e.is_err());
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
        let names: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names, vec![std::ffi::OsString::from("out.txt")]);
        assert!(temporaries().is_empty());
        // The longest legal name: the temporary's name is cut to fit.
        let long = dir.join(format!("{}.png", "a".repeat(251)));
        write_bytes_atomically(&long, b"x").unwrap();
        assert_eq!(std::fs::read(&long).unwrap(), b"x");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn planted_links_are_not_followed() {
        let dir = temp_dir("links");
        std::fs::write(dir.join("victim.txt"), b"precious").unwrap();
        // Links where the old predictable names were, and the output itself a link.
        for pid in std::process::id()..std::process::id() + 4 {
            std::os::unix::fs::symlink(dir.join("victim.txt"), dir.join(format!(".o.png.{pid}.tmp"))).unwrap();
        }
        write_bytes_atomically(&dir.join("o.png"), b"image").unwrap();
        assert_eq!(std::fs::read(dir.join("victim.txt")).unwrap(), b"precious");
        std::os::unix::fs::symlink(dir.join("victim.txt"), dir.join("link.png")).unwrap();
        assert!(check_output(&dir.join("link.png"), "the image", &[]).unwrap_err().message.contains("a symbolic link"));
        assert!(write_bytes_atomically(&dir.join("link.png"), b"image").is_err());
        assert_eq!(std::fs::read(dir.join("victim.txt")).unwrap(), b"precious");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
