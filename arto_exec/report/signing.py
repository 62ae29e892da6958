"""Ed25519 station keys: the private key signs each run's MANIFEST, the public key (or its id) checks it.

Keys are PEM files: the private key PKCS#8 without a passphrase (protect it with file permissions, 0600), the
public key SubjectPublicKeyInfo. A key's id is the first 16 hex digits of the sha256 of its raw 32 bytes.
"""

from __future__ import annotations

import base64
import hashlib
import os
from pathlib import Path

from cryptography.exceptions import InvalidSignature
from cryptography.hazmat.primitives import serialization
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey, Ed25519PublicKey

from ..errors import InputError

ALGORITHM = "Ed25519"


def generate_key(private_path: Path) -> tuple[Path, Path]:
    """Write a new key pair (``private_path`` and ``private_path`` + ``.pub``); never overwrites."""
    private_path = Path(private_path)
    public_path = private_path.with_name(private_path.name + ".pub")
    for p in (private_path, public_path):
        if p.exists():
            raise InputError(f"{p}: already exists; not overwritten")
    key = Ed25519PrivateKey.generate()
    pem = key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                            serialization.NoEncryption())
    fd = os.open(private_path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "wb") as fh:
        fh.write(pem)
    public_path.write_bytes(key.public_key().public_bytes(serialization.Encoding.PEM,
                                                           serialization.PublicFormat.SubjectPublicKeyInfo))
    return private_path, public_path


def load_private_key(path: Path) -> Ed25519PrivateKey:
    try:
        key = serialization.load_pem_private_key(Path(path).read_bytes(), password=None)
    except (OSError, ValueError, TypeError) as exc:
        raise InputError(f"{path}: not a readable unencrypted PEM private key ({exc})") from None
    if not isinstance(key, Ed25519PrivateKey):
        raise InputError(f"{path}: not an Ed25519 key")
    return key


def load_public_key(path: Path) -> bytes:
    """The raw 32 bytes of a public key file (PEM public key, or a private key whose public half is taken)."""
    data = Path(path).read_bytes()
    try:
        key = serialization.load_pem_public_key(data)
    except ValueError:
        key = load_private_key(path).public_key()
    except OSError as exc:
        raise InputError(f"{path}: {exc.strerror}") from None
    if not isinstance(key, Ed25519PublicKey):
        raise InputError(f"{path}: not an Ed25519 key")
    return raw_public(key)


def raw_public(key: Ed25519PublicKey) -> bytes:
    return key.public_bytes(serialization.Encoding.Raw, serialization.PublicFormat.Raw)


def key_id(raw_public_key: bytes) -> str:
    return hashlib.sha256(raw_public_key).hexdigest()[:16]


def sign(key: Ed25519PrivateKey, data: bytes) -> bytes:
    """The signature file's content: base64 of the 64-byte signature, one line."""
    return base64.b64encode(key.sign(data)) + b"\n"


def check_signature(raw_public_key: bytes, signature_file: bytes, data: bytes) -> str | None:
    """None when the signature is valid, else what is wrong with it."""
    try:
        sig = base64.b64decode(signature_file.removesuffix(b"\n"), validate=True)
        if base64.b64encode(sig) + b"\n" != signature_file:  # one exact form: the file itself is not hashed
            raise ValueError("not the single base64 line a signature file holds")
        Ed25519PublicKey.from_public_bytes(raw_public_key).verify(sig, data)
    except InvalidSignature:
        return "signature does not match the MANIFEST (forged, or the MANIFEST was changed)"
    except ValueError as exc:
        return f"signature unreadable ({exc})"
    return None
