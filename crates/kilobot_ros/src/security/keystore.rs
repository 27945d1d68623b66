//! A keystore and its enclaves laid out as `ros2 security create_keystore`
//! and `create_enclave` lay them out, so that either tool's keystore works
//! with the other's nodes:
//!
//! ```text
//! KEYSTORE/public/ca.cert.pem          identity_ca.cert.pem, permissions_ca.cert.pem -> ca.cert.pem
//! KEYSTORE/private/ca.key.pem          identity_ca.key.pem, permissions_ca.key.pem -> ca.key.pem
//! KEYSTORE/enclaves/governance.xml     and governance.p7s, signed by the permissions CA
//! KEYSTORE/enclaves/<name>/            cert.pem, key.pem, permissions.xml, permissions.p7s,
//!                                      and links to the two CA certificates and governance.p7s
//! ```
//!
//! Keys are ECDSA on prime256v1 (DDS Security 9.3.1), certificates X.509 v3
//! signed with SHA-256, valid from a day ago for ten years, as SROS2 makes
//! them; documents are S/MIME (PKCS #7, detached, text) as SROS2 signs them.
//! OpenSSL does the cryptography: rustdds's security plugins link it
//! already, so it costs no new dependency.

use super::permissions::{Role, governance_xml, permissions_xml};
use super::{SecurityError, enclave_dir, now_unix, read_cert};
use openssl::asn1::{Asn1Integer, Asn1Time};
use openssl::bn::{BigNum, MsbOption};
use openssl::ec::{EcGroup, EcKey};
use openssl::hash::MessageDigest;
use openssl::nid::Nid;
use openssl::pkcs7::{Pkcs7, Pkcs7Flags};
use openssl::pkey::{PKey, Private};
use openssl::stack::Stack;
use openssl::x509::extension::BasicConstraints;
use openssl::x509::{X509, X509NameBuilder};
use std::path::{Path, PathBuf};

/// The common name of a keystore's CA, as SROS2 names it.
pub const CA_COMMON_NAME: &str = "sros2CA";
const DAY: i64 = 86_400;
/// How long a certificate is valid: ten years, as SROS2's.
const VALID_DAYS: i64 = 3650;

fn err(path: &Path) -> impl Fn(openssl::error::ErrorStack) -> SecurityError + '_ {
    move |e| SecurityError::new(path, format!("OpenSSL: {e}"))
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> SecurityError + '_ {
    move |e| SecurityError::new(path, e.to_string())
}

/// Whether `root` holds a keystore (its CA files and signed governance).
pub fn is_keystore(root: &Path) -> bool {
    ["public/identity_ca.cert.pem", "public/permissions_ca.cert.pem", "private/identity_ca.key.pem"]
        .iter()
        .chain(&["private/permissions_ca.key.pem", "enclaves/governance.p7s"])
        .all(|f| root.join(f).is_file())
}

/// `kilobots security create-keystore ROOT`: a CA (one for identity and
/// permissions, as SROS2's default) and the governance of `domain`,
/// signed. Refuses a folder that already holds a keystore.
pub fn create_keystore(root: &Path, domain: u16) -> Result<(), SecurityError> {
    if is_keystore(root) {
        return Err(SecurityError::new(root, "already a keystore (nothing was changed)"));
    }
    for d in ["public", "private", "enclaves"] {
        std::fs::create_dir_all(root.join(d)).map_err(io(&root.join(d)))?;
    }
    let (cert_path, key_path) = (root.join("public/ca.cert.pem"), root.join("private/ca.key.pem"));
    let key = new_key(&key_path)?;
    let cert = new_cert(CA_COMMON_NAME, &key, None, &cert_path, now_unix())?;
    write_key(&key_path, &key)?;
    std::fs::write(&cert_path, cert.to_pem().map_err(err(&cert_path))?).map_err(io(&cert_path))?;
    for role in ["identity_ca", "permissions_ca"] {
        link(Path::new("ca.cert.pem"), &root.join(format!("public/{role}.cert.pem")))?;
        link(Path::new("ca.key.pem"), &root.join(format!("private/{role}.key.pem")))?;
    }
    let gov = root.join("enclaves/governance.xml");
    std::fs::write(&gov, governance_xml(domain)).map_err(io(&gov))?;
    sign_file(root, &gov, &root.join("enclaves/governance.p7s"))
}

/// `kilobots security create-enclave ROOT NAME`: the identity of enclave
/// `name` (certificate `CN=<name>` from the identity CA, its key) and its
/// permissions for `role` on `domain`, signed by the permissions CA. An
/// existing certificate and key are kept (as SROS2 does); the permissions
/// are written anew.
pub fn create_enclave(root: &Path, name: &str, role: &Role, domain: u16) -> Result<PathBuf, SecurityError> {
    create_enclave_issued_at(root, name, role, domain, now_unix())
}

/// [`create_enclave`] with a new certificate issued as if at unix time
/// `issued` (valid from a day before it for ten years): e.g. one that has
/// expired, to see a participant refuse it.
pub fn create_enclave_issued_at(
    root: &Path,
    name: &str,
    role: &Role,
    domain: u16,
    issued: i64,
) -> Result<PathBuf, SecurityError> {
    if !is_keystore(root) {
        return Err(SecurityError::new(root, "not a keystore (make it with `kilobots security create-keystore`)"));
    }
    let dir = enclave_dir(root, name)?;
    std::fs::create_dir_all(&dir).map_err(io(&dir))?;
    let rel_to_root = std::iter::repeat_n("..", Path::new(name.trim_start_matches('/')).components().count() + 1)
        .collect::<PathBuf>();
    for f in ["identity_ca.cert.pem", "permissions_ca.cert.pem"] {
        link(&rel_to_root.join("public").join(f), &dir.join(f))?;
    }
    link(&rel_to_root.join("enclaves/governance.p7s"), &dir.join("governance.p7s"))?;
    let (cert_path, key_path) = (dir.join("cert.pem"), dir.join("key.pem"));
    let now = issued;
    if !(cert_path.is_file() && key_path.is_file()) {
        let ca_key = read_key(&root.join("private/identity_ca.key.pem"))?;
        let ca_cert = read_cert(&root.join("public/identity_ca.cert.pem"))?;
        let key = new_key(&key_path)?;
        let cert = new_cert(name, &key, Some((&ca_cert, &ca_key)), &cert_path, now)?;
        write_key(&key_path, &key)?;
        std::fs::write(&cert_path, cert.to_pem().map_err(err(&cert_path))?).map_err(io(&cert_path))?;
    }
    let cert = read_cert(&cert_path)?;
    let (from, to) = (unix_of(cert.not_before(), &cert_path)?, unix_of(cert.not_after(), &cert_path)?);
    let xml_path = dir.join("permissions.xml");
    std::fs::write(&xml_path, permissions_xml(name, domain, &role.grants(), from, to)).map_err(io(&xml_path))?;
    sign_file(root, &xml_path, &dir.join("permissions.p7s"))?;
    Ok(dir)
}

/// Signs `xml` with the keystore's permissions CA into S/MIME `p7s`.
fn sign_file(root: &Path, xml: &Path, p7s: &Path) -> Result<(), SecurityError> {
    let cert = read_cert(&root.join("public/permissions_ca.cert.pem"))?;
    let key = read_key(&root.join("private/permissions_ca.key.pem"))?;
    let content = std::fs::read(xml).map_err(io(xml))?;
    let flags = Pkcs7Flags::DETACHED | Pkcs7Flags::TEXT;
    let certs = Stack::new().map_err(err(p7s))?;
    let signed = Pkcs7::sign(&cert, &key, &certs, &content, flags).map_err(err(p7s))?;
    let smime = signed.to_smime(&content, flags).map_err(err(p7s))?;
    std::fs::write(p7s, smime).map_err(io(p7s))
}

fn new_key(path: &Path) -> Result<PKey<Private>, SecurityError> {
    let group = EcGroup::from_curve_name(Nid::X9_62_PRIME256V1).map_err(err(path))?;
    PKey::from_ec_key(EcKey::generate(&group).map_err(err(path))?).map_err(err(path))
}

/// A certificate `CN=<cn>` for `key`, signed by `issuer` (or self-signed: a CA), valid from a day before `now`.
fn new_cert(
    cn: &str,
    key: &PKey<Private>,
    issuer: Option<(&X509, &PKey<Private>)>,
    path: &Path,
    now: i64,
) -> Result<X509, SecurityError> {
    let e = err(path);
    let mut name = X509NameBuilder::new().map_err(&e)?;
    name.append_entry_by_nid(Nid::COMMONNAME, cn).map_err(&e)?;
    let name = name.build();
    let mut b = X509::builder().map_err(&e)?;
    b.set_version(2).map_err(&e)?;
    let mut serial = BigNum::new().map_err(&e)?;
    serial.rand(159, MsbOption::MAYBE_ZERO, false).map_err(&e)?;
    let serial = Asn1Integer::from_bn(&serial).map_err(&e)?;
    b.set_serial_number(&serial).map_err(&e)?;
    b.set_subject_name(&name).map_err(&e)?;
    b.set_pubkey(key).map_err(&e)?;
    let (from, to) =
        (Asn1Time::from_unix(now - DAY).map_err(&e)?, Asn1Time::from_unix(now + VALID_DAYS * DAY).map_err(&e)?);
    b.set_not_before(&from).map_err(&e)?;
    b.set_not_after(&to).map_err(&e)?;
    match issuer {
        None => {
            b.set_issuer_name(&name).map_err(&e)?;
            b.append_extension(BasicConstraints::new().critical().ca().pathlen(1).build().map_err(&e)?).map_err(&e)?;
            b.sign(key, MessageDigest::sha256()).map_err(&e)?;
        }
        Some((ca_cert, ca_key)) => {
            b.set_issuer_name(ca_cert.subject_name()).map_err(&e)?;
            b.append_extension(BasicConstraints::new().build().map_err(&e)?).map_err(&e)?;
            b.sign(ca_key, MessageDigest::sha256()).map_err(&e)?;
        }
    }
    Ok(b.build())
}

fn write_key(path: &Path, key: &PKey<Private>) -> Result<(), SecurityError> {
    use std::os::unix::fs::OpenOptionsExt;
    let pem = key.private_key_to_pem_pkcs8().map_err(err(path))?;
    let mut f =
        std::fs::OpenOptions::new().write(true).create(true).truncate(true).mode(0o600).open(path).map_err(io(path))?;
    std::io::Write::write_all(&mut f, &pem).map_err(io(path))
}

fn read_key(path: &Path) -> Result<PKey<Private>, SecurityError> {
    let pem = std::fs::read(path).map_err(io(path))?;
    PKey::private_key_from_pem(&pem).map_err(|_| SecurityError::new(path, "not a PEM private key"))
}

/// Unix seconds of an ASN.1 time.
fn unix_of(t: &openssl::asn1::Asn1TimeRef, path: &Path) -> Result<i64, SecurityError> {
    let d = Asn1Time::from_unix(0).map_err(err(path))?.diff(t).map_err(err(path))?;
    Ok(i64::from(d.days) * DAY + i64::from(d.secs))
}

/// Removes the file or link at `path`, if there is one.
fn remove_if_there(path: &Path) -> Result<(), SecurityError> {
    match path.symlink_metadata() {
        Ok(_) => std::fs::remove_file(path).map_err(io(path)),
        Err(_) => Ok(()),
    }
}

/// A relative symlink `dst -> src`, replacing what `dst` was (as SROS2's `create_symlink`).
fn link(src: &Path, dst: &Path) -> Result<(), SecurityError> {
    remove_if_there(dst)?;
    std::os::unix::fs::symlink(src, dst).map_err(io(dst))
}

/// Makes an identity for `name` from another CA than the keystore's (a
/// stranger's, to check that the graph refuses it): a fresh CA and a
/// certificate and key from it, written into the enclave folder `dir` as
/// its `identity_ca.cert.pem`, `cert.pem` and `key.pem` (links replaced).
pub fn create_foreign_identity(dir: &Path, name: &str) -> Result<(), SecurityError> {
    let now = now_unix();
    let ca_key = new_key(dir)?;
    let ca = new_cert("stranger CA", &ca_key, None, dir, now)?;
    let key = new_key(dir)?;
    let cert = new_cert(name, &key, Some((&ca, &ca_key)), dir, now)?;
    for (file, pem) in [("identity_ca.cert.pem", &ca), ("cert.pem", &cert)] {
        let path = dir.join(file);
        remove_if_there(&path)?;
        std::fs::write(&path, pem.to_pem().map_err(err(&path))?).map_err(io(&path))?;
    }
    let key_path = dir.join("key.pem");
    remove_if_there(&key_path)?;
    write_key(&key_path, &key)
}
