"""competences: the skills an attempt's exercise assesses

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-23 22:02:42.148533
"""
from alembic import op
import sqlalchemy as sa


revision = '0002'
down_revision = '0001'
branch_labels = None
depends_on = None


def upgrade():
    op.create_table('attempt_competence',
    sa.Column('attempt_id', sa.String(length=36), nullable=False),
    sa.Column('competence', sa.String(length=64), nullable=False),
    sa.ForeignKeyConstraint(['attempt_id'], ['attempt.id'], name=op.f('fk_attempt_competence_attempt_id_attempt'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('attempt_id', 'competence', name=op.f('pk_attempt_competence'))
    )
    with op.batch_alter_table('attempt_competence', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_attempt_competence_competence'), ['competence'], unique=False)



def downgrade():
    with op.batch_alter_table('attempt_competence', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_attempt_competence_competence'))

    op.drop_table('attempt_competence')
