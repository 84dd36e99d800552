from pjreport import hookimpl


@hookimpl
def pjreport_report_section_models():
    return []
