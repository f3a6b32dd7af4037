"""cardiocal.muscle"""
