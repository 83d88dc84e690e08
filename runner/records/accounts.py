"""Who may use a centre's server: instructors (name + password) and stations (a token).

Usage::

    add_instructor(db, "maria", password)      # argon2id hash (argon2-cffi); RecordError if taken
    check_instructor(db, "maria", password)    # the name as stored, or None
    token = add_station(db, "sim-3")           # a new random token, shown once (its sha256 is kept)
    check_station(db, token)                   # the station's name, or None
    session_secret(db)                         # the key that signs the server's cookies (made once)

Passwords are hashed with argon2id by argon2-cffi (its defaults: the parameters travel inside
the hash, and a hash made with older parameters is re-made at the next login).  A station token
is 192 random bits, so a plain sha256 of it is as safe to keep as the token is to guess.
"""
from __future__ import annotations

import hashlib
import hmac
import secrets

from sqlalchemy import select

from .models import Instructor, Setting, Station, utcnow
from .record import RecordError, check_name, name_key

PASSWORD_MIN = 8
PASSWORD_MAX = 1024


def _hasher():
    from argon2 import PasswordHasher

    return PasswordHasher()


def add_instructor(db, name: str, password: str, replace: bool = False) -> str:
    name = check_name(name, "instructor")
    if not isinstance(password, str) or not PASSWORD_MIN <= len(password) <= PASSWORD_MAX:
        raise RecordError(f"password: {PASSWORD_MIN}..{PASSWORD_MAX} characters")
    digest = _hasher().hash(password)
    with db.session(write=True) as s, s.begin():
        row = s.scalars(select(Instructor).where(Instructor.key == name_key(name))).first()
        if row is not None and not replace:
            raise RecordError(f"instructor {name!r}: already there (--replace to set a new password)")
        if row is None:
            s.add(Instructor(name=name, key=name_key(name), password_hash=digest, created=utcnow()))
        else:
            row.password_hash = digest
    return name


def check_instructor(db, name, password) -> str | None:
    from argon2.exceptions import InvalidHashError, VerificationError

    if not isinstance(name, str) or not isinstance(password, str) or len(password) > PASSWORD_MAX:
        return None
    hasher = _hasher()
    with db.session() as s:
        row = s.scalars(select(Instructor).where(Instructor.key == name_key(name.strip()))).first()
        if row is None:
            hasher.hash(password)            # the same time whether the name exists or not
            return None
        try:
            hasher.verify(row.password_hash, password)
        except (VerificationError, InvalidHashError):
            return None
        name, rid, stale = row.name, row.id, hasher.check_needs_rehash(row.password_hash)
    if stale:                    # made with older parameters: made again with today's
        with db.session(write=True) as s, s.begin():
            s.get(Instructor, rid).password_hash = hasher.hash(password)
    return name


def instructors(db) -> list[str]:
    with db.session() as s:
        return list(s.scalars(select(Instructor.name).order_by(Instructor.key)).all())


def _token_hash(token: str) -> str:
    return hashlib.sha256(token.encode("utf-8", "replace")).hexdigest()


def add_station(db, name: str) -> str:
    """A new token for the station ``name`` (made when missing; an old token stops working)."""
    name = check_name(name, "station")
    token = secrets.token_hex(24)
    with db.session(write=True) as s, s.begin():
        row = s.scalars(select(Station).where(Station.key == name_key(name))).first()
        if row is None:
            s.add(Station(name=name, key=name_key(name), token_hash=_token_hash(token), created=utcnow()))
        else:
            row.token_hash = _token_hash(token)
    return token


def check_station(db, token) -> str | None:
    if not isinstance(token, str) or not 16 <= len(token) <= 200:
        return None
    digest = _token_hash(token)
    with db.session() as s:
        row = s.scalars(select(Station).where(Station.token_hash == digest)).first()
        if row is None or not hmac.compare_digest(row.token_hash, digest):
            return None
        return row.name


def session_secret(db) -> str:
    with db.session() as s:
        row = s.get(Setting, "session_secret")
        if row is not None:
            return row.value
    from sqlalchemy.exc import IntegrityError

    try:
        with db.session(write=True) as s, s.begin():
            s.add(Setting(key="session_secret", value=secrets.token_hex(32)))
    except IntegrityError:
        pass
    with db.session() as s:
        return s.get(Setting, "session_secret").value
