"""cardiocal.mesh"""
