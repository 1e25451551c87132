//! The schema's migrations, run at start-up, and the rewordings they
//! allow: sqlx refuses a database whose applied migration no longer has the
//! checksum it was applied with, so a migration whose comments were
//! reworded (its statements unchanged) names the checksum of its earlier
//! wording here, and a database that holds that one is told the new one
//! before the migrations run. A build older than the rewording then
//! refuses the database, as it would after any new migration.

use sqlx::migrate::{MigrateError, Migrator};
use sqlx::{Database, Encode, Executor, IntoArguments, Pool, Type};

/// The SQLite schema.
pub static SQLITE: Migrator = sqlx::migrate!("./migrations/sqlite");

/// The PostgreSQL schema.
pub static POSTGRES: Migrator = sqlx::migrate!("./migrations/postgres");

/// A migration reworded in its comments only: its version and the SHA-384
/// (hex) of the wording databases may have applied.
#[derive(Debug, Clone, Copy)]
pub struct Reworded {
    /// The migration's version.
    pub version: i64,
    /// The checksum of the earlier wording, as `sha384sum` prints it.
    pub earlier_checksum: &'static str,
}

impl Reworded {
    /// The checksum of the earlier wording, as bytes.
    pub fn earlier_checksum_bytes(&self) -> Vec<u8> {
        let hex = self.earlier_checksum;
        (0..hex.len())
            .step_by(2)
            .map(|i| u8::from_str_radix(&hex[i..i + 2], 16).expect("a checksum is hex"))
            .collect()
    }
}

/// SQLite's reworded migrations.
pub const SQLITE_REWORDED: &[Reworded] = &[Reworded {
    version: 3,
    earlier_checksum: "44078e8e111f8fc30ceeb043a9c1c6458536b51551dfadff23e5470b0819833ff6f63d667fee5d66358a9048901db052",
}];

/// PostgreSQL's reworded migrations.
pub const POSTGRES_REWORDED: &[Reworded] = &[Reworded {
    version: 1,
    earlier_checksum: "94f78c4901faf78074e2aa01b8c89c129c6de2d10c2568871c5eafe6cf495192ef73bc01dbd71cace38c0024efa59f38",
}];

/// Runs `migrator` on `pool`, after telling a database that applied an
/// earlier wording of a migration in `reworded` its current checksum.
/// `has_table` is the database's query for whether sqlx's bookkeeping
/// table exists (a fresh database has none).
pub(super) async fn migrate<DB>(
    pool: &Pool<DB>,
    migrator: &Migrator,
    reworded: &[Reworded],
    has_table: &str,
) -> Result<(), MigrateError>
where
    DB: Database,
    DB::Connection: sqlx::migrate::Migrate,
    for<'e> &'e Pool<DB>: Executor<'e, Database = DB>,
    for<'q> DB::Arguments<'q>: IntoArguments<'q, DB>,
    for<'q> Vec<u8>: Encode<'q, DB> + Type<DB>,
    for<'q> i64: Encode<'q, DB> + Type<DB>,
    for<'r> (bool,): sqlx::FromRow<'r, DB::Row>,
{
    let (exists,): (bool,) = sqlx::query_as(has_table).fetch_one(pool).await?;
    if exists {
        for change in reworded {
            let Some(current) = migrator.iter().find(|m| m.version == change.version) else {
                continue;
            };
            sqlx::query(
                "UPDATE _sqlx_migrations SET checksum = $1 WHERE version = $2 AND checksum = $3",
            )
            .bind(current.checksum.to_vec())
            .bind(change.version)
            .bind(change.earlier_checksum_bytes())
            .execute(pool)
            .await?;
        }
    }
    migrator.run(pool).await
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_rewording_names_a_migration_with_a_new_checksum() {
        for (migrator, reworded) in [(&SQLITE, SQLITE_REWORDED), (&POSTGRES, POSTGRES_REWORDED)] {
            for change in reworded {
                let current = migrator
                    .iter()
                    .find(|m| m.version == change.version)
                    .expect("a reworded migration exists");
                let earlier = change.earlier_checksum_bytes();
                assert_eq!(earlier.len(), 48, "a SHA-384");
                assert_ne!(*current.checksum, earlier[..], "the wording changed");
            }
        }
    }
}
