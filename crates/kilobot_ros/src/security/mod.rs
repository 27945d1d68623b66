//! DDS Security as SROS2 sets it up: a keystore of CA certificates and one
//! enclave per participant (its identity certificate and key, the signed
//! governance and permissions), switched on by the same environment
//! variables as ROS 2 (`ROS_SECURITY_ENABLE=true`, `ROS_SECURITY_KEYSTORE`,
//! `ROS_SECURITY_STRATEGY`, `ROS_SECURITY_ENCLAVE_OVERRIDE`) or by
//! `--secure KEYSTORE`.
//!
//! - [`Security`]: whether this process runs secured, and from which keystore.
//! - [`Enclave`]: one participant's files, checked before the participant
//!   exists ([`Security::enclave`]), so that a missing file, an expired
//!   certificate or a permissions document that does not cover a topic is one
//!   line naming the file, not a graph that silently never connects.
//! - [`keystore`]: `kilobots security create-keystore` / `create-enclave`,
//!   the files `ros2 security` writes, made with OpenSSL.
//! - [`permissions`]: what each node of the graph may publish and subscribe
//!   ([`permissions::Role`]), written into an enclave's permissions and
//!   checked against them.
//!
//! The DDS side (authentication, access control, encryption) is rustdds's
//! builtin plugins; this module only finds, checks and writes the files.

pub mod keystore;
pub mod permissions;

use openssl::pkcs7::{Pkcs7, Pkcs7Flags};
use openssl::stack::Stack;
use openssl::x509::X509;
use openssl::x509::store::X509StoreBuilder;
use std::path::{Path, PathBuf};

pub use permissions::{Access, Role};

/// A security file that cannot be used, or a keystore that is not there:
/// the file (or folder) and what is wrong with it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}: {why}", path.display())]
pub struct SecurityError {
    pub path: PathBuf,
    pub why: String,
}

impl SecurityError {
    pub fn new(path: impl Into<PathBuf>, why: impl Into<String>) -> SecurityError {
        SecurityError { path: path.into(), why: why.into() }
    }
}

/// What to do when security is asked for but an enclave's files are missing
/// (`ROS_SECURITY_STRATEGY`, as in rcl).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Strategy {
    /// `Enforce`: refuse to start.
    Enforce,
    /// Anything else: warn and run that participant without security.
    Permissive,
}

/// Whether this process's participants run secured: off, or a keystore,
/// a strategy and perhaps an enclave that every participant uses.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Security {
    keystore: Option<Keystore>,
}

#[derive(Debug, Clone, PartialEq, Eq)]
struct Keystore {
    root: PathBuf,
    strategy: Strategy,
    /// `ROS_SECURITY_ENCLAVE_OVERRIDE`, else `--enclave`: the enclave of every participant.
    enclave: Option<String>,
}

/// The environment variables of SROS2.
pub const ENV_ENABLE: &str = "ROS_SECURITY_ENABLE";
pub const ENV_KEYSTORE: &str = "ROS_SECURITY_KEYSTORE";
pub const ENV_STRATEGY: &str = "ROS_SECURITY_STRATEGY";
pub const ENV_ENCLAVE_OVERRIDE: &str = "ROS_SECURITY_ENCLAVE_OVERRIDE";

impl Security {
    /// No security: plain DDS.
    pub fn off() -> Security {
        Security::default()
    }

    /// Secured from `keystore`, enforced (what `--secure KEYSTORE` asks for).
    pub fn enforced(keystore: impl Into<PathBuf>) -> Security {
        Security { keystore: Some(Keystore { root: keystore.into(), strategy: Strategy::Enforce, enclave: None }) }
    }

    /// As ROS 2 decides it: `flag` (`--secure KEYSTORE`) turns security on
    /// and enforces it; otherwise `ROS_SECURITY_ENABLE=true` does, with the
    /// keystore of `ROS_SECURITY_KEYSTORE` and the strategy of
    /// `ROS_SECURITY_STRATEGY` (`Enforce`, or permissive). `enclave`
    /// (`--enclave`) names the enclave of every participant, unless
    /// `ROS_SECURITY_ENCLAVE_OVERRIDE` does.
    pub fn from_env(flag: Option<&Path>, enclave: Option<&str>) -> Result<Security, SecurityError> {
        Security::from_vars(flag, enclave, |k| std::env::var(k).ok())
    }

    /// [`Security::from_env`] over any source of variables (for tests).
    pub fn from_vars(
        flag: Option<&Path>,
        enclave: Option<&str>,
        var: impl Fn(&str) -> Option<String>,
    ) -> Result<Security, SecurityError> {
        let set = |k: &str| var(k).filter(|v| !v.is_empty());
        let enclave = match set(ENV_ENCLAVE_OVERRIDE).or(enclave.map(str::to_string)) {
            Some(e) => Some(valid_enclave_name(&e)?.to_string()),
            None => None,
        };
        let (root, strategy) = match flag {
            Some(k) => (k.to_path_buf(), Strategy::Enforce),
            None if var(ENV_ENABLE).as_deref() == Some("true") => {
                let strategy = if var(ENV_STRATEGY).as_deref() == Some("Enforce") {
                    Strategy::Enforce
                } else {
                    Strategy::Permissive
                };
                match set(ENV_KEYSTORE) {
                    Some(k) => (PathBuf::from(k), strategy),
                    None => {
                        return Err(SecurityError::new(
                            format!("${ENV_KEYSTORE}"),
                            format!("not set, but {ENV_ENABLE}=true asks for security: name the keystore"),
                        ));
                    }
                }
            }
            None => return Ok(Security::off()),
        };
        if !root.is_dir() {
            return Err(SecurityError::new(
                &root,
                "no such keystore (make one with `kilobots security create-keystore`)",
            ));
        }
        Ok(Security { keystore: Some(Keystore { root, strategy, enclave }) })
    }

    /// Whether participants run secured.
    pub fn is_on(&self) -> bool {
        self.keystore.is_some()
    }

    /// The keystore, when on.
    pub fn keystore(&self) -> Option<&Path> {
        self.keystore.as_ref().map(|k| k.root.as_path())
    }

    /// The enclave of a participant whose own enclave is `default_name`
    /// (unless an override names another), its files checked: `None` when
    /// security is off, or permissive and the enclave is missing (then a
    /// warning on stderr).
    pub fn enclave(&self, default_name: &str) -> Result<Option<Enclave>, SecurityError> {
        let Some(ks) = &self.keystore else { return Ok(None) };
        let name = ks.enclave.as_deref().unwrap_or(default_name);
        let dir = enclave_dir(&ks.root, name)?;
        if !dir.is_dir() && ks.strategy == Strategy::Permissive {
            eprintln!(
                "warning: {}: no such enclave; {ENV_STRATEGY} is not Enforce, so this participant runs without security",
                dir.display()
            );
            return Ok(None);
        }
        Enclave::open(name, &dir).map(Some)
    }
}

impl Security {
    /// [`Security::enclave`], then its permissions checked to cover what a
    /// participant in `role` does in simulator namespace `ns` (a ROS prefix,
    /// empty for bare names) with the graph's `robots`.
    pub fn enclave_for(
        &self,
        default_name: &str,
        role: &Role,
        ns: &str,
        robots: &permissions::Robots,
    ) -> Result<Option<Enclave>, SecurityError> {
        let e = self.enclave(default_name)?;
        if let Some(e) = &e {
            e.check_allows(&role.accesses(ns, robots))?;
        }
        Ok(e)
    }
}

/// The folder of enclave `name` in keystore `root`: `root/enclaves/<name>`.
pub fn enclave_dir(root: &Path, name: &str) -> Result<PathBuf, SecurityError> {
    let name = valid_enclave_name(name)?;
    Ok(root.join("enclaves").join(name.trim_start_matches('/')))
}

/// `name` if it is a valid enclave name: a fully qualified ROS namespace
/// such as `/kilobots/sim` (tokens of letters, digits and `_`, none
/// starting with a digit).
pub fn valid_enclave_name(name: &str) -> Result<&str, SecurityError> {
    let bad = |why: &str| Err(SecurityError::new(format!("enclave '{name}'"), why.to_string()));
    let Some(rest) = name.strip_prefix('/') else { return bad("must start with '/' (e.g. /kilobots/sim)") };
    if rest.is_empty() {
        return Ok(name);
    }
    for token in rest.split('/') {
        let ok = !token.is_empty()
            && token.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            && !token.starts_with(|c: char| c.is_ascii_digit());
        if !ok {
            return bad("each part between '/' must be letters, digits and '_', not starting with a digit");
        }
    }
    Ok(name)
}

/// The files of one enclave, as rmw looks for them.
pub const ENCLAVE_FILES: [&str; 6] =
    ["identity_ca.cert.pem", "cert.pem", "key.pem", "permissions_ca.cert.pem", "governance.p7s", "permissions.p7s"];

/// One participant's enclave: its name and folder, its files checked.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Enclave {
    pub name: String,
    pub dir: PathBuf,
    /// The permissions document (the XML inside `permissions.p7s`).
    permissions: permissions::Permissions,
}

impl Enclave {
    /// Checks an enclave's files as far as a participant's start-up needs:
    /// all there, the identity certificate issued by the identity CA and
    /// valid now, governance and permissions signed by the permissions CA,
    /// the permissions granting this certificate's subject now.
    pub fn open(name: &str, dir: &Path) -> Result<Enclave, SecurityError> {
        if !dir.is_dir() {
            return Err(SecurityError::new(
                dir,
                format!("no such enclave (make it with `kilobots security create-enclave KEYSTORE {name}`)"),
            ));
        }
        for f in ENCLAVE_FILES {
            let p = dir.join(f);
            if !p.is_file() {
                return Err(SecurityError::new(
                    p,
                    "missing (every enclave has the six files of `ros2 security create_enclave`)",
                ));
            }
        }
        let identity_ca = read_cert(&dir.join("identity_ca.cert.pem"))?;
        let cert_path = dir.join("cert.pem");
        let cert = read_cert(&cert_path)?;
        check_valid_now(&dir.join("identity_ca.cert.pem"), &identity_ca)?;
        check_valid_now(&cert_path, &cert)?;
        let ca_key = identity_ca
            .public_key()
            .map_err(|e| SecurityError::new(dir.join("identity_ca.cert.pem"), e.to_string()))?;
        if !cert.verify(&ca_key).unwrap_or(false) {
            return Err(SecurityError::new(
                &cert_path,
                "not issued by this keystore's identity CA (identity_ca.cert.pem)",
            ));
        }
        let key_path = dir.join("key.pem");
        let key = std::fs::read(&key_path).map_err(|e| SecurityError::new(&key_path, e.to_string()))?;
        let key = openssl::pkey::PKey::private_key_from_pem(&key)
            .map_err(|_| SecurityError::new(&key_path, "not a PEM private key (an encrypted key is not supported)"))?;
        let matches = cert.public_key().map(|p| p.public_eq(&key)).unwrap_or(false);
        if !matches {
            return Err(SecurityError::new(&key_path, "does not belong to cert.pem"));
        }
        let perm_ca_path = dir.join("permissions_ca.cert.pem");
        let perm_ca = read_cert(&perm_ca_path)?;
        check_valid_now(&perm_ca_path, &perm_ca)?;
        verified_smime(&dir.join("governance.p7s"), &perm_ca)?;
        let perm_path = dir.join("permissions.p7s");
        let xml = verified_smime(&perm_path, &perm_ca)?;
        let subject = subject_name(&cert);
        let permissions = permissions::Permissions::parse(&xml, &subject, now_unix())
            .map_err(|why| SecurityError::new(&perm_path, why))?;
        Ok(Enclave { name: name.to_string(), dir: dir.to_path_buf(), permissions })
    }

    /// Checks that the permissions allow every access in `needs`; the
    /// error names `permissions.p7s`, the first access they do not allow
    /// and how many more.
    pub fn check_allows(&self, needs: &[Access]) -> Result<(), SecurityError> {
        let denied: Vec<&Access> = needs.iter().filter(|a| !self.permissions.allows(a)).collect();
        let Some(first) = denied.first() else { return Ok(()) };
        let domain = crate::net::domain_id().unwrap_or(0);
        if !self.permissions.names_domain(domain) && !self.permissions.domains().is_empty() {
            return Err(SecurityError::new(
                self.dir.join("permissions.p7s"),
                format!(
                    "enclave {} may act on domain {} only, and this participant is on domain {domain} (ROS_DOMAIN_ID): make the keystore and its enclaves with ROS_DOMAIN_ID={domain}, or run on the keystore's domain",
                    self.name,
                    self.permissions.domains(),
                ),
            ));
        }
        let more = match denied.len() - 1 {
            0 => String::new(),
            n => format!(" (nor {n} more of what this node does)"),
        };
        Err(SecurityError::new(
            self.dir.join("permissions.p7s"),
            format!("enclave {} may not {first}{more}: its permissions do not cover it", self.name),
        ))
    }

    /// The participant's USER_DATA as Jazzy's RMWs write it: `enclave=<name>;`.
    pub fn user_data(&self) -> Vec<u8> {
        format!("enclave={};", self.name).into_bytes()
    }
}

pub(crate) fn read_cert(path: &Path) -> Result<X509, SecurityError> {
    let pem = std::fs::read(path).map_err(|e| SecurityError::new(path, e.to_string()))?;
    X509::from_pem(&pem).map_err(|_| SecurityError::new(path, "not a PEM X.509 certificate"))
}

pub(crate) fn now_unix() -> i64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs() as i64)
}

fn check_valid_now(path: &Path, cert: &X509) -> Result<(), SecurityError> {
    let now = openssl::asn1::Asn1Time::from_unix(now_unix()).map_err(|e| SecurityError::new(path, e.to_string()))?;
    if cert.not_after() < now {
        return Err(SecurityError::new(path, format!("certificate expired on {}", cert.not_after())));
    }
    if cert.not_before() > now {
        return Err(SecurityError::new(path, format!("certificate not valid before {}", cert.not_before())));
    }
    Ok(())
}

/// The subject of `cert` as DDS Security writes it in a grant, e.g. `CN=/kilobots/sim`.
pub fn subject_name(cert: &X509) -> String {
    cert.subject_name()
        .entries()
        .map(|e| {
            let key = e.object().nid().short_name().unwrap_or("?");
            let value = e.data().to_string().unwrap_or_default();
            format!("{key}={value}")
        })
        .collect::<Vec<_>>()
        .join(",")
}

/// The content of the S/MIME signed document at `path`, its signature
/// checked against `ca` (as a DDS participant checks governance and permissions).
fn verified_smime(path: &Path, ca: &X509) -> Result<String, SecurityError> {
    let bytes = std::fs::read(path).map_err(|e| SecurityError::new(path, e.to_string()))?;
    let (p7, content) =
        Pkcs7::from_smime(&bytes).map_err(|_| SecurityError::new(path, "not an S/MIME signed document"))?;
    let mut store = X509StoreBuilder::new().map_err(|e| SecurityError::new(path, e.to_string()))?;
    store.add_cert(ca.clone()).map_err(|e| SecurityError::new(path, e.to_string()))?;
    let store = store.build();
    let certs = Stack::new().map_err(|e| SecurityError::new(path, e.to_string()))?;
    let mut out = Vec::new();
    p7.verify(&certs, &store, content.as_deref(), Some(&mut out), Pkcs7Flags::TEXT)
        .map_err(|_| SecurityError::new(path, "signature does not verify against permissions_ca.cert.pem"))?;
    String::from_utf8(out).map_err(|_| SecurityError::new(path, "signed content is not UTF-8 text"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vars<'a>(set: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| set.iter().find(|(n, _)| *n == k).map(|(_, v)| v.to_string())
    }

    #[test]
    fn the_sros2_variables_decide_as_rcl_does() {
        let dir = tempfile::tempdir().unwrap();
        let ks = dir.path().to_str().unwrap();
        // Off unless ROS_SECURITY_ENABLE is exactly "true".
        assert!(!Security::from_vars(None, None, vars(&[("ROS_SECURITY_ENABLE", "1")])).unwrap().is_on());
        assert!(!Security::from_vars(None, None, vars(&[])).unwrap().is_on());
        let on =
            Security::from_vars(None, None, vars(&[("ROS_SECURITY_ENABLE", "true"), ("ROS_SECURITY_KEYSTORE", ks)]));
        assert_eq!(on.unwrap().keystore.unwrap().strategy, Strategy::Permissive);
        let enforced = Security::from_vars(
            None,
            None,
            vars(&[
                ("ROS_SECURITY_ENABLE", "true"),
                ("ROS_SECURITY_KEYSTORE", ks),
                ("ROS_SECURITY_STRATEGY", "Enforce"),
            ]),
        );
        assert_eq!(enforced.unwrap().keystore.unwrap().strategy, Strategy::Enforce);
        // The flag enforces; the override wins over --enclave.
        let flag =
            Security::from_vars(Some(dir.path()), Some("/a/b"), vars(&[("ROS_SECURITY_ENCLAVE_OVERRIDE", "/c")]))
                .unwrap();
        let k = flag.keystore.unwrap();
        assert_eq!((k.strategy, k.enclave.as_deref()), (Strategy::Enforce, Some("/c")));
        let e = Security::from_vars(None, None, vars(&[("ROS_SECURITY_ENABLE", "true")])).unwrap_err();
        assert!(e.to_string().contains("ROS_SECURITY_KEYSTORE: not set"), "{e}");
        let e = Security::from_vars(Some(Path::new("/no/such")), None, vars(&[])).unwrap_err();
        assert_eq!(e.to_string(), "/no/such: no such keystore (make one with `kilobots security create-keystore`)");
    }

    #[test]
    fn enclave_names_are_ros_namespaces() {
        for ok in ["/", "/kilobots/sim", "/a_1/b"] {
            assert!(valid_enclave_name(ok).is_ok(), "{ok}");
        }
        for bad in ["kilobots", "/a//b", "/a/", "/1a", "/a-b", "/a/../b"] {
            assert!(valid_enclave_name(bad).is_err(), "{bad}");
        }
        assert_eq!(enclave_dir(Path::new("/ks"), "/kilobots/sim").unwrap(), Path::new("/ks/enclaves/kilobots/sim"));
    }

    #[test]
    fn a_keystore_made_here_checks_out_and_its_certificates_are_sros2s() {
        let dir = tempfile::tempdir().unwrap();
        let ks = dir.path().join("ks");
        keystore::create_keystore(&ks, 0).unwrap();
        assert!(keystore::create_keystore(&ks, 0).unwrap_err().why.contains("already a keystore"));
        keystore::create_enclave(&ks, "/kilobots/ga", &Role::Ga, 0).unwrap();
        let e = Security::enforced(&ks).enclave("/kilobots/ga").unwrap().unwrap();
        e.check_allows(&Role::Ga.accesses("/sim_2", &permissions::Robots::Only(vec![0, 1]))).unwrap();
        let denied = e.check_allows(&Role::Sim.accesses("", &permissions::Robots::All)).unwrap_err();
        assert!(denied.why.starts_with("enclave /kilobots/ga may not publish"), "{denied}");
        let cert = read_cert(&e.dir.join("cert.pem")).unwrap();
        assert_eq!(subject_name(&cert), "CN=/kilobots/ga");
        let ca = read_cert(&ks.join("public/ca.cert.pem")).unwrap();
        assert_eq!(subject_name(&ca), "CN=sros2CA");
        let curve = cert.public_key().unwrap().ec_key().unwrap().group().curve_name();
        assert_eq!(curve, Some(openssl::nid::Nid::X9_62_PRIME256V1));
        // A tampered permissions document no longer verifies.
        let p7s = e.dir.join("permissions.p7s");
        let text = std::fs::read_to_string(&p7s).unwrap().replace("rt/ga/generation", "rt/ga/generatioN");
        std::fs::write(&p7s, text).unwrap();
        let err = Enclave::open("/kilobots/ga", &e.dir).unwrap_err();
        assert!(err.why.contains("signature does not verify"), "{err}");
    }
}
