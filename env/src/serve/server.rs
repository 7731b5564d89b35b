//! The gRPC server: dm_env_rpc's `Environment` service over tonic, one task per connection,
//! the env's work on blocking threads, limits, the bearer token and TLS.

use std::collections::HashMap;
use std::net::{SocketAddr, ToSocketAddrs};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use tokio::sync::{mpsc, oneshot};
use tokio_stream::wrappers::{ReceiverStream, TcpListenerStream};
use tonic::{Request, Response, Status, Streaming};

use super::access::DataAccess;
use super::proto::environment_request::Payload as Req;
use super::proto::environment_response::Payload as Resp;
use super::proto::environment_server::{Environment, EnvironmentServer};
use super::proto::{
    CreateWorldResponse, DestroyWorldResponse, EnvironmentRequest, EnvironmentResponse, JoinWorldResponse,
    LeaveWorldResponse, ResetResponse, ResetWorldResponse,
};
use super::world::EnvCache;
use super::{ServeError, World};

/// Where `r2s2r serve` listens unless told otherwise: loopback only, dm_env_rpc's usual port.
pub const DEFAULT_ADDRESS: &str = "127.0.0.1:50051";

/// What a server allows; going past a limit is an error response, never a crash.
#[derive(Clone, Debug, PartialEq)]
pub struct ServeLimits {
    /// Worlds one connection may hold at once (default 16).
    pub worlds_per_connection: usize,
    /// Worlds the server holds at once, over all connections (default 256).
    pub total_worlds: usize,
    /// Largest request or response, bytes (default 64 MiB: a depth observation of 6 views at
    /// 640 × 480 with its masks is 14.7 MB).
    pub max_message_bytes: usize,
    /// A connection that sends nothing for this long is closed and its worlds freed (default
    /// 10 minutes).
    pub idle_timeout: Duration,
}

impl ServeLimits {
    /// Checks each limit against its documented range (the CLI's flags name them).
    pub fn validate(&self) -> Result<(), ServeError> {
        let bad = |flag: &str, v: String, range: &str| {
            Err(ServeError::Start(format!("{flag}: value {v}: must be in {range}")))
        };
        for (flag, v) in
            [("--max-worlds-per-connection", self.worlds_per_connection), ("--max-worlds", self.total_worlds)]
        {
            if !(1..=100_000).contains(&v) {
                return bad(flag, v.to_string(), "1-100000");
            }
        }
        if !(1024..=1 << 30).contains(&self.max_message_bytes) {
            return bad("--max-message-bytes", self.max_message_bytes.to_string(), "1024-2^30");
        }
        let idle = self.idle_timeout.as_secs_f64();
        if !(idle > 0.0 && idle <= 86_400.0) {
            return bad("--idle-timeout", format!("{idle}"), "(0, 86400] s");
        }
        Ok(())
    }
}

impl Default for ServeLimits {
    fn default() -> Self {
        ServeLimits {
            worlds_per_connection: 16,
            total_worlds: 256,
            max_message_bytes: 64 << 20,
            idle_timeout: Duration::from_secs(600),
        }
    }
}

/// A server's certificate chain and private key, PEM.
#[derive(Clone, Debug)]
pub struct TlsIdentity {
    /// The certificate chain.
    pub cert: Vec<u8>,
    /// The private key.
    pub key: Vec<u8>,
}

impl TlsIdentity {
    /// Reads the PEM files.
    pub fn read(cert: &std::path::Path, key: &std::path::Path) -> Result<TlsIdentity, ServeError> {
        let read = |flag: &str, p: &std::path::Path| {
            std::fs::read(p).map_err(|e| ServeError::Start(format!("{flag} {}: {e}", p.display())))
        };
        Ok(TlsIdentity { cert: read("--tls-cert", cert)?, key: read("--tls-key", key)? })
    }
}

/// The bearer token in `path`: its first line, trimmed; an empty one is an error.
pub fn read_token(path: &std::path::Path) -> Result<String, ServeError> {
    let bad = |why: String| ServeError::Start(format!("--token-file {}: {why}", path.display()));
    let meta = std::fs::metadata(path).map_err(|e| bad(e.to_string()))?;
    // A token is short; a large or special file is a mistake (a FIFO would block the start).
    if !meta.is_file() || meta.len() > 4096 {
        return Err(bad("expected a regular file of at most 4096 bytes".into()));
    }
    let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
    let token = text.lines().next().unwrap_or("").trim().to_string();
    if token.is_empty() || token.chars().any(|c| c.is_whitespace() || c.is_control()) {
        return Err(bad("the first line must be the token: printable, no spaces".into()));
    }
    Ok(token)
}

/// Everything `r2s2r serve` is started with.
#[derive(Clone, Debug)]
pub struct ServeConfig {
    /// `HOST:PORT`; port 0 picks a free one ([`ServerHandle::local_addr`] tells).
    pub address: String,
    /// The bearer token every call must carry as `authorization: Bearer TOKEN`, if any.
    pub token: Option<String>,
    /// TLS, if any.
    pub tls: Option<TlsIdentity>,
    /// Allow binding beyond loopback without a token.
    pub insecure: bool,
    /// The limits.
    pub limits: ServeLimits,
    /// The files clients may name.
    pub access: DataAccess,
}

/// A running server.
pub struct ServerHandle {
    addr: SocketAddr,
    stop: Option<oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<Result<(), ServeError>>>,
    stats: Arc<Shared>,
}

impl ServerHandle {
    /// The address the server listens on.
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// Worlds held now, over all connections.
    pub fn worlds(&self) -> usize {
        self.stats.worlds.load(Ordering::SeqCst)
    }

    /// Whether the server stopped by itself (an error; [`ServerHandle::stop`] returns it).
    pub fn is_finished(&self) -> bool {
        self.thread.as_ref().is_none_or(|t| t.is_finished())
    }

    /// Stops accepting, closes every connection and waits for the server to end.
    pub fn stop(mut self) -> Result<(), ServeError> {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        match self.thread.take().map(|t| t.join()) {
            Some(Ok(r)) => r,
            Some(Err(_)) => {
                Err(ServeError::Internal { request: "serve", message: "the server thread panicked".into() })
            }
            None => Ok(()),
        }
    }
}

impl Drop for ServerHandle {
    fn drop(&mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
    }
}

/// State shared by a server's connections.
struct Shared {
    access: DataAccess,
    limits: ServeLimits,
    worlds: AtomicUsize,
    next_world: AtomicU64,
    envs: EnvCache,
}

/// One count in [`Shared::worlds`], given back when its world is dropped.
struct Counted(Arc<Shared>);

impl Drop for Counted {
    fn drop(&mut self) {
        self.0.worlds.fetch_sub(1, Ordering::SeqCst);
    }
}

/// A world of a connection, with its count.
struct Slot {
    world: Mutex<World>,
    _count: Counted,
}

/// Binds `config.address` and serves on a thread of its own until [`ServerHandle::stop`].
pub fn start(config: ServeConfig) -> Result<ServerHandle, ServeError> {
    config.limits.validate()?;
    let addr = config
        .address
        .to_socket_addrs()
        .map_err(|e| ServeError::Start(format!("--address {}: {e}", config.address)))?
        .next()
        .ok_or_else(|| ServeError::Start(format!("--address {}: resolves to no address", config.address)))?;
    if !addr.ip().is_loopback() && config.token.is_none() && !config.insecure {
        return Err(ServeError::Start(format!(
            "--address {addr}: binding beyond loopback without --token-file lets anyone on the network run \
             simulations here; give a token, or --insecure to allow it"
        )));
    }
    if config.token.as_deref().is_some_and(|t| t.is_empty() || t.chars().any(|c| c.is_whitespace() || c.is_control())) {
        return Err(ServeError::Start("--token-file: the token is empty or holds whitespace".into()));
    }
    let listener =
        std::net::TcpListener::bind(addr).map_err(|e| ServeError::Start(format!("--address {addr}: {e}")))?;
    let addr = listener.local_addr().map_err(|e| ServeError::Start(format!("--address {addr}: {e}")))?;
    listener.set_nonblocking(true).map_err(|e| ServeError::Start(format!("--address {addr}: {e}")))?;
    let shared = Arc::new(Shared {
        access: config.access.clone(),
        limits: config.limits.clone(),
        worlds: AtomicUsize::new(0),
        next_world: AtomicU64::new(1),
        envs: EnvCache::default(),
    });
    let (stop, stopped) = oneshot::channel::<()>();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .thread_name("r2s2r-serve")
        .build()
        .map_err(|e| ServeError::Start(format!("the server's runtime: {e}")))?;
    let state = shared.clone();
    let thread = std::thread::Builder::new()
        .name("r2s2r-serve".into())
        .spawn(move || {
            let out = runtime.block_on(run(listener, config, state, stopped));
            // A step in flight on a blocking thread is not waited for.
            runtime.shutdown_timeout(GRACE);
            out
        })
        .map_err(|e| ServeError::Start(format!("the server's thread: {e}")))?;
    Ok(ServerHandle { addr, stop: Some(stop), thread: Some(thread), stats: shared })
}

async fn run(
    listener: std::net::TcpListener,
    config: ServeConfig,
    shared: Arc<Shared>,
    stopped: oneshot::Receiver<()>,
) -> Result<(), ServeError> {
    let listener = tokio::net::TcpListener::from_std(listener).map_err(|e| ServeError::Start(e.to_string()))?;
    let bytes = config.limits.max_message_bytes;
    let service =
        EnvironmentServer::new(Service { shared }).max_decoding_message_size(bytes).max_encoding_message_size(bytes);
    let expected = config.token.as_ref().map(|t| format!("Bearer {t}"));
    let check = move |req: Request<()>| -> Result<Request<()>, Status> {
        let Some(expected) = &expected else { return Ok(req) };
        let given = req.metadata().get("authorization").map(|v| v.as_bytes()).unwrap_or_default();
        if same_bytes(given, expected.as_bytes()) {
            Ok(req)
        } else {
            Err(Status::unauthenticated("this server needs the metadata `authorization: Bearer TOKEN`"))
        }
    };
    let service = tonic::service::interceptor::InterceptedService::new(service, check);
    let mut builder = tonic::transport::Server::builder()
        .tcp_nodelay(true)
        .http2_keepalive_interval(Some(Duration::from_secs(30)))
        .http2_keepalive_timeout(Some(Duration::from_secs(20)));
    if let Some(tls) = &config.tls {
        let identity = tonic::transport::Identity::from_pem(&tls.cert, &tls.key);
        builder = builder
            .tls_config(tonic::transport::ServerTlsConfig::new().identity(identity))
            .map_err(|e| ServeError::Start(format!("--tls-cert/--tls-key: {e}")))?;
    }
    let (graceful, graceful_rx) = oneshot::channel::<()>();
    let serving = builder.add_service(service).serve_with_incoming_shutdown(TcpListenerStream::new(listener), async {
        let _ = graceful_rx.await;
    });
    // A stop asks the connections to finish and, after GRACE, drops those still open (a client
    // that keeps its stream open would otherwise hold the server forever).
    tokio::select! {
        r = serving => r.map_err(|e| ServeError::Start(format!("serving: {e}"))),
        _ = async {
            let _ = stopped.await;
            let _ = graceful.send(());
            tokio::time::sleep(GRACE).await;
        } => Ok(()),
    }
}

/// How long a stopping server waits for its connections and steps in flight.
const GRACE: Duration = Duration::from_secs(1);

/// Compares in time that depends only on the lengths, so that a token is not guessed byte by byte.
fn same_bytes(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

struct Service {
    shared: Arc<Shared>,
}

#[tonic::async_trait]
impl Environment for Service {
    type ProcessStream = ReceiverStream<Result<EnvironmentResponse, Status>>;

    async fn process(
        &self,
        request: Request<Streaming<EnvironmentRequest>>,
    ) -> Result<Response<Self::ProcessStream>, Status> {
        let mut inbound = request.into_inner();
        let (tx, rx) = mpsc::channel(4);
        let shared = self.shared.clone();
        tokio::spawn(async move {
            let idle = shared.limits.idle_timeout;
            let mut conn = Connection { shared, worlds: HashMap::new(), joined: None };
            loop {
                let message = match tokio::time::timeout(idle, inbound.message()).await {
                    Err(_) => {
                        let why = format!("idle for {} s: the connection and its worlds are closed", idle.as_secs());
                        let _ = tx.send(Err(Status::deadline_exceeded(why))).await;
                        break;
                    }
                    // A malformed or oversized message ends the stream with its status; a client
                    // that went away ends it too. Either way its worlds go with it.
                    Ok(Err(status)) => {
                        let _ = tx.send(Err(status)).await;
                        break;
                    }
                    Ok(Ok(None)) => break,
                    Ok(Ok(Some(m))) => m,
                };
                let payload = conn.handle(message).await.unwrap_or_else(|e| Resp::Error(e.status()));
                if tx.send(Ok(EnvironmentResponse { payload: Some(payload) })).await.is_err() {
                    break;
                }
            }
        });
        Ok(Response::new(ReceiverStream::new(rx)))
    }
}

/// One client's stream: its worlds and the one it joined.
struct Connection {
    shared: Arc<Shared>,
    worlds: HashMap<String, Arc<Slot>>,
    joined: Option<String>,
}

impl Connection {
    async fn handle(&mut self, message: EnvironmentRequest) -> Result<Resp, ServeError> {
        let Some(request) = message.payload else {
            return Err(ServeError::argument("request", "empty", "an EnvironmentRequest needs a payload"));
        };
        match request {
            Req::CreateWorld(r) => {
                let limits = &self.shared.limits;
                if self.worlds.len() >= limits.worlds_per_connection {
                    return Err(ServeError::Limit {
                        what: "worlds on this connection",
                        limit: limits.worlds_per_connection,
                        flag: "--max-worlds-per-connection",
                    });
                }
                if self.shared.worlds.fetch_add(1, Ordering::SeqCst) >= limits.total_worlds {
                    self.shared.worlds.fetch_sub(1, Ordering::SeqCst);
                    return Err(ServeError::Limit {
                        what: "worlds on this server",
                        limit: limits.total_worlds,
                        flag: "--max-worlds",
                    });
                }
                let count = Counted(self.shared.clone());
                let shared = self.shared.clone();
                let world = blocking("create_world", move || {
                    World::create(&r.settings, &shared.access, &shared.envs, shared.limits.max_message_bytes)
                })
                .await?;
                let name = format!("world-{}", self.shared.next_world.fetch_add(1, Ordering::SeqCst));
                self.worlds.insert(name.clone(), Arc::new(Slot { world: Mutex::new(world), _count: count }));
                Ok(Resp::CreateWorld(CreateWorldResponse { world_name: name }))
            }
            Req::JoinWorld(r) => {
                if let Some(j) = &self.joined {
                    return Err(ServeError::Order(format!("already joined to world {j:?}: leave it first")));
                }
                if let Some(k) = r.settings.keys().next() {
                    return Err(ServeError::argument(k.as_str(), "given", "joining a world takes no settings"));
                }
                let slot = self.slot(&r.world_name)?;
                let specs = lock(&slot).specs();
                self.joined = Some(r.world_name);
                Ok(Resp::JoinWorld(JoinWorldResponse { specs: Some(specs) }))
            }
            Req::Step(r) => {
                let slot = self.joined_slot("step")?;
                self.run("step", slot, move |w| w.step(&r.actions, &r.requested_observations)).await.map(Resp::Step)
            }
            Req::Reset(r) => {
                let slot = self.joined_slot("reset")?;
                let specs = self
                    .run("reset", slot, move |w| {
                        w.reset(&r.settings)?;
                        Ok(w.specs())
                    })
                    .await?;
                Ok(Resp::Reset(ResetResponse { specs: Some(specs) }))
            }
            Req::ResetWorld(r) => {
                let slot = self.slot(&r.world_name)?;
                lock(&slot).reset_world(&r.settings)?;
                Ok(Resp::ResetWorld(ResetWorldResponse {}))
            }
            Req::LeaveWorld(_) => {
                self.joined = None;
                Ok(Resp::LeaveWorld(LeaveWorldResponse {}))
            }
            Req::DestroyWorld(r) => {
                self.slot(&r.world_name)?;
                if self.joined.as_deref() == Some(r.world_name.as_str()) {
                    return Err(ServeError::Order(format!("world {:?} is joined: leave it first", r.world_name)));
                }
                self.worlds.remove(&r.world_name);
                Ok(Resp::DestroyWorld(DestroyWorldResponse {}))
            }
            Req::Extension(_) => Err(ServeError::Unsupported("extension requests")),
        }
    }

    fn slot(&self, name: &str) -> Result<Arc<Slot>, ServeError> {
        self.worlds.get(name).cloned().ok_or_else(|| ServeError::NoWorld(name.into()))
    }

    fn joined_slot(&self, what: &str) -> Result<Arc<Slot>, ServeError> {
        match &self.joined {
            Some(name) => self.slot(name),
            None => Err(ServeError::Order(format!("{what} before joining a world: send JoinWorldRequest first"))),
        }
    }

    /// Runs `f` on the joined world on a blocking thread. A panic destroys the world (its
    /// state is unknown) and is reported.
    async fn run<T: Send + 'static>(
        &mut self,
        request: &'static str,
        slot: Arc<Slot>,
        f: impl FnOnce(&mut World) -> Result<T, ServeError> + Send + 'static,
    ) -> Result<T, ServeError> {
        let out = blocking(request, move || f(&mut lock(&slot))).await;
        if let Err(ServeError::Internal { .. }) = &out
            && let Some(name) = self.joined.take()
        {
            self.worlds.remove(&name);
        }
        out
    }
}

/// The world of `slot`; a lock poisoned by a panic still holds a world (the panic destroyed it
/// as far as the client knows).
fn lock(slot: &Slot) -> std::sync::MutexGuard<'_, World> {
    slot.world.lock().unwrap_or_else(|e| e.into_inner())
}

/// Runs `f` on tokio's blocking threads, turning a panic into [`ServeError::Internal`].
async fn blocking<T: Send + 'static>(
    request: &'static str,
    f: impl FnOnce() -> Result<T, ServeError> + Send + 'static,
) -> Result<T, ServeError> {
    match tokio::task::spawn_blocking(f).await {
        Ok(r) => r,
        Err(e) => {
            let message = match e.try_into_panic() {
                Ok(p) => p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "a panic".into()),
                Err(e) => e.to_string(),
            };
            Err(ServeError::Internal { request, message: format!("{message}; the world is destroyed") })
        }
    }
}
