//! How the values both databases store alike are bound and read, so that
//! one statement's text serves both: JSON already encoded, and the enums
//! stored by their names.

use sqlx::encode::IsNull;
use sqlx::error::BoxDynError;
use sqlx::postgres::types::Oid;
use sqlx::postgres::{PgArgumentBuffer, PgTypeInfo};
use sqlx::{Database, Encode, Postgres, Sqlite, Type};

/// JSON text bound as a parameter: `json` on PostgreSQL, where `jsonb`
/// would sort the keys of the bodies given back, and text on SQLite.
#[derive(Debug, Clone, Copy)]
pub(super) struct JsonText<'a>(pub &'a str);

/// PostgreSQL's `json` type.
const JSON_OID: Oid = Oid(114);

impl Type<Postgres> for JsonText<'_> {
    fn type_info() -> PgTypeInfo {
        PgTypeInfo::with_oid(JSON_OID)
    }
}

impl Encode<'_, Postgres> for JsonText<'_> {
    fn encode_by_ref(&self, buf: &mut PgArgumentBuffer) -> Result<IsNull, BoxDynError> {
        // `json`'s binary form is its text.
        buf.extend_from_slice(self.0.as_bytes());
        Ok(IsNull::No)
    }
}

impl Type<Sqlite> for JsonText<'_> {
    fn type_info() -> <Sqlite as Database>::TypeInfo {
        <str as Type<Sqlite>>::type_info()
    }
}

impl<'q> Encode<'q, Sqlite> for JsonText<'q> {
    fn encode_by_ref(
        &self,
        buf: &mut <Sqlite as Database>::ArgumentBuffer<'q>,
    ) -> Result<IsNull, BoxDynError> {
        <&str as Encode<'q, Sqlite>>::encode(self.0, buf)
    }
}

/// How many rows a statement changed: sqlx gives each database's result
/// its own inherent method.
pub(super) trait RowsAffected {
    /// The count.
    fn rows_affected(&self) -> u64;
}

impl RowsAffected for sqlx::sqlite::SqliteQueryResult {
    fn rows_affected(&self) -> u64 {
        sqlx::sqlite::SqliteQueryResult::rows_affected(self)
    }
}

impl RowsAffected for sqlx::postgres::PgQueryResult {
    fn rows_affected(&self) -> u64 {
        sqlx::postgres::PgQueryResult::rows_affected(self)
    }
}

/// A value stored as one of a fixed set of names.
pub trait Named: Sized + 'static {
    /// What the store holds for it.
    fn name(&self) -> &'static str;
    /// It, from what the store holds.
    fn from_name(name: &str) -> Option<Self>;
    /// What it is, for the error on a name it does not know.
    const WHAT: &'static str;
}

/// Implements the store's encoding of [`Named`] types: text in both
/// databases. (A blanket impl over every `Named` would collide with
/// sqlx's own impls.)
macro_rules! stored_by_name {
    ($($named:ty),+ $(,)?) => {$(
        impl<DB: ::sqlx::Database> ::sqlx::Type<DB> for $named
        where
            str: ::sqlx::Type<DB>,
        {
            fn type_info() -> DB::TypeInfo {
                <str as ::sqlx::Type<DB>>::type_info()
            }

            fn compatible(ty: &DB::TypeInfo) -> bool {
                <str as ::sqlx::Type<DB>>::compatible(ty)
            }
        }

        impl<'q, DB: ::sqlx::Database> ::sqlx::Encode<'q, DB> for $named
        where
            &'q str: ::sqlx::Encode<'q, DB>,
        {
            fn encode_by_ref(&self, buf: &mut DB::ArgumentBuffer<'q>) -> Result<::sqlx::encode::IsNull, ::sqlx::error::BoxDynError> {
                <&str as ::sqlx::Encode<'q, DB>>::encode($crate::store::columns::Named::name(self), buf)
            }
        }

        impl<'r, DB: ::sqlx::Database> ::sqlx::Decode<'r, DB> for $named
        where
            &'r str: ::sqlx::Decode<'r, DB>,
        {
            fn decode(value: DB::ValueRef<'r>) -> Result<Self, ::sqlx::error::BoxDynError> {
                let name = <&str as ::sqlx::Decode<'r, DB>>::decode(value)?;
                <$named as $crate::store::columns::Named>::from_name(name).ok_or_else(|| {
                    format!("unknown {} {name:?}", <$named as $crate::store::columns::Named>::WHAT).into()
                })
            }
        }
    )+};
}

pub(crate) use stored_by_name;
